"""Novel points on a learned manifold: projected ambient and near-data samples, tangent walks."""

from __future__ import annotations

import torch

from ._validation import non_negative, positive, positive_int
from .config import ProjectionConfig
from .lsml import LSML
from .projection import Projection, ProjectionResult


def anchor_bounds(model: LSML, margin: float = 0.1) -> tuple[torch.Tensor, torch.Tensor]:
    """Bounding box of the training points, widened by ``margin`` of its extent per side.

    Returns:
        low (D,), high (D,).
    """
    non_negative("margin", margin)
    lo, hi = model.anchors.min(0).values, model.anchors.max(0).values
    pad = margin * (hi - lo)
    return lo - pad, hi + pad


@torch.no_grad()
def sample_projected(
    model: LSML,
    n: int,
    generator: torch.Generator,
    low: torch.Tensor | None = None,
    high: torch.Tensor | None = None,
    config: ProjectionConfig | None = None,
) -> ProjectionResult:
    """Uniform ambient samples in a box, projected onto the manifold.

    Args:
        model: the learned manifold.
        n: number of samples.
        generator: source of randomness (seed it for reproducibility).
        low: (D,) box low corner; default the widened anchor bounds.
        high: (D,) box high corner.
        config: projection settings.

    Returns:
        The :class:`ProjectionResult` of the n samples; use ``converged`` to filter.
    """
    positive_int("n", n)
    if low is None or high is None:
        lo, hi = anchor_bounds(model)
        low = lo if low is None else low
        high = hi if high is None else high
    u = torch.rand(n, model.ambient_dim, generator=generator, dtype=model.theta.dtype)
    u = u.to(model.anchors.device)
    return Projection(model, config)(low + u * (high - low))


@torch.no_grad()
def sample_on_manifold(
    model: LSML,
    n: int,
    generator: torch.Generator,
    tangent_scale: float = 1.0,
    config: ProjectionConfig | None = None,
) -> ProjectionResult:
    r"""Samples near the training data: a random anchor plus tangent noise, projected.

    Each sample picks a training point :math:`a` uniformly, moves it by
    :math:`Q(a)\,\epsilon` with :math:`\epsilon \sim \mathcal N(0, s^2 I_d)`, s =
    ``tangent_scale`` neighbour scales, and projects the result onto the manifold starting at
    :math:`a`. Far fewer projections fail than for box samples (:func:`sample_projected`), but
    the samples follow the training data's density, not a uniform law on the box: mRRT with
    it departs from seed Algorithm 2, so planners offer it only as an opt-in.

    Args:
        model: the learned manifold.
        n: number of samples.
        generator: CPU source of randomness (draws: n anchor indices, then (n, d) normals).
        tangent_scale: s, standard deviation of the tangent noise [neighbour scales], >= 0.
        config: projection settings.

    Returns:
        The :class:`ProjectionResult` of the n samples (``points`` (n, D)); use ``converged``
        to filter.
    """
    positive_int("n", n)
    non_negative("tangent_scale", tangent_scale)
    dev, dtype = model.anchors.device, model.theta.dtype
    idx = torch.randint(len(model.anchors), (n,), generator=generator).to(dev)
    eps = torch.randn(n, model.manifold_dim, generator=generator, dtype=dtype).to(dev)
    start = model.anchors[idx]  # (n, D)
    q = model._basis(start)  # (n, D, d)
    x = start + (tangent_scale * model.neighbour_scale) * (q @ eps[..., None])[..., 0]
    return Projection(model, config)(x, start=start.clone())


@torch.no_grad()
def tangent_walk(
    model: LSML, start: torch.Tensor, n_steps: int, step_length: float, generator: torch.Generator
) -> torch.Tensor:
    """Random walks along the manifold: each step moves ``step_length`` along a random unit
    tangent direction (small steps, as large ones drift off the manifold).

    Args:
        model: the learned manifold.
        start: (B, D) start points on the manifold.
        n_steps: steps per walk.
        step_length: length of each step [original units].
        generator: source of randomness.

    Returns:
        (B, n_steps + 1, D) walks, start included.
    """
    positive_int("n_steps", n_steps)
    positive("step_length", step_length)
    x = model._check(start)
    out = [x]
    for _ in range(n_steps):
        q = model._basis(x)
        u = torch.randn(len(x), model.manifold_dim, generator=generator, dtype=x.dtype).to(x.device)
        u = u / u.norm(dim=1, keepdim=True).clamp_min(1e-300)
        x = x + step_length * (q @ u[..., None])[..., 0]
        out.append(x)
    return torch.stack(out, 1)
