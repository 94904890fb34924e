"""Pure torch array kernels of LSML queries: RBF features, tangents, projection and snake steps.

Each kernel takes plain tensors (no modules, no configs) and does exactly the arithmetic of the
batched reference path, so that :class:`~torchmanifold.Projection` and
:class:`~torchmanifold.Snake` are thin loops around them, and a compiled mirror
(:mod:`torchmanifold.compiled`) implements the same kernels one point at a time.
"""

from __future__ import annotations

import torch

from .linalg import orthonormalize


def rbf_features(
    xn: torch.Tensor, centres: torch.Tensor, sigma2: torch.Tensor, constant_feature: bool
) -> torch.Tensor:
    r"""Gaussian RBF features :math:`\phi_k = \exp(-\|x - \mu_k\|^2 / 2\sigma^2)`.

    The squared distance is expanded as :math:`\|x\|^2 - 2 x\cdot\mu + \|\mu\|^2` (a third of
    cdist's cost on small batches; the cancellation error, ~1e-14 in normalised units, is far
    below sigma^2, 30-62 on the shipped models) and clamped at 0.

    Args:
        xn: (B, D) points in normalised units.
        centres: (K, D) RBF centres in normalised units.
        sigma2: () width sigma^2 [normalised units squared].
        constant_feature: append a constant 1 feature.

    Returns:
        (B, F) features, F = K (+1 with the constant feature).
    """
    c = centres
    d2 = torch.addmm(c.square().sum(1), xn, c.T, alpha=-2.0)  # (B, K)
    d2 = (d2 + xn.square().sum(1, keepdim=True)).clamp_min(0)
    phi = torch.exp(d2 / (-2 * sigma2))
    if constant_feature:
        phi = torch.cat([phi, torch.ones_like(phi[:, :1])], dim=1)
    return phi


def tangents(
    x: torch.Tensor,
    theta: torch.Tensor,
    centres: torch.Tensor,
    sigma2: torch.Tensor,
    offset: torch.Tensor,
    scale: torch.Tensor,
    constant_feature: bool,
) -> torch.Tensor:
    r"""Warping field :math:`H(x) = \text{scale}\,\Theta\,\phi((x - \text{offset})/\text{scale})`.

    Args:
        x: (B, D) points [original units].
        theta: (D, d, F) weights.
        centres: (K, D) centres [normalised units].
        sigma2: () RBF width.
        offset: (D,) normalisation offset [original units].
        scale: () normalisation scale [original units].
        constant_feature: whether F = K + 1.

    Returns:
        (B, D, d) H(x) in original units (columns span the tangent space, not orthonormal).
    """
    phi = rbf_features((x - offset) / scale, centres, sigma2, constant_feature)
    dim, d, f = theta.shape
    return (phi @ (scale * theta.reshape(dim * d, f)).T).reshape(len(x), dim, d)


def tangent_basis(h: torch.Tensor) -> torch.Tensor:
    """Orthonormal tangent basis orth(H): (B, D, d) -> (B, D, d); see :func:`orthonormalize`."""
    return orthonormalize(h)


def capped(step: torch.Tensor, cap: float) -> torch.Tensor:
    """Scale rows of (B, D) ``step`` down to norm <= cap [original units]."""
    n = step.norm(dim=1, keepdim=True)
    return step * (cap / n.clamp_min(cap))


def projection_step(
    q: torch.Tensor,
    x: torch.Tensor,
    cur: torch.Tensor,
    alpha: torch.Tensor,
    residual: torch.Tensor,
    step_size: float,
    cap: float,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    r"""One gradient projection step :math:`x' + \alpha Q Q^\top (x - x')`, capped.

    The step size adapts per point: halved where the tangential residual grew since the last
    step, else grown 1.5x up to ``step_size``.

    Args:
        q: (B, D, d) orthonormal bases at ``cur``.
        x: (B, D) points being projected.
        cur: (B, D) current estimates x'.
        alpha: (B,) step sizes of the previous step.
        residual: (B,) tangential residuals of the previous step (inf at the start).
        step_size: largest alpha.
        cap: largest step length [original units].

    Returns:
        residual (B,) :math:`\|Q^\top (x - x')\|` at ``cur``, the new alpha (B,), and the
        step (B, D) to add to ``cur`` (whether to take it is the caller's stopping test).
    """
    coef = (q.transpose(1, 2) @ (x - cur)[..., None])[..., 0]  # (B, d)
    res = coef.norm(dim=1)
    alpha = torch.where(res > residual, 0.5 * alpha, (1.5 * alpha).clamp(max=step_size))
    step = capped(alpha[:, None] * (q @ coef[..., None])[..., 0], cap)
    return res, alpha, step


def snake_step(q: torch.Tensor, path: torch.Tensor, step_size: float, cap: float) -> torch.Tensor:
    r"""One relaxation step of snakes' interior points (all points move at once):
    :math:`\chi_k - \text{cap}(\alpha Q Q^\top (2\chi_k - \chi_{k-1} - \chi_{k+1}))`.

    Args:
        q: (B (T-2), D, d) orthonormal bases at the interior points, snake-major.
        path: (B, T, D) snakes.
        step_size: alpha.
        cap: largest move of a point [original units].

    Returns:
        (B (T-2), D) the moved interior points, snake-major.
    """
    dim = path.shape[-1]
    inner = path[:, 1:-1]
    g = 2 * inner - path[:, :-2] - path[:, 2:]  # (B, T-2, D)
    flat = inner.reshape(-1, dim)
    gt = (q @ (q.transpose(1, 2) @ g.reshape(-1, dim, 1)))[..., 0]
    return flat - capped(step_size * gt, cap)


def polyline_lengths(paths: torch.Tensor) -> torch.Tensor:
    """(B, T, D) -> (B,) sum of segment lengths."""
    return (paths[:, 1:] - paths[:, :-1]).norm(dim=-1).sum(1)
