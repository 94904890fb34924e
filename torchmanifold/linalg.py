"""Small batched linear-algebra helpers: orthonormal frames and principal angles."""

from __future__ import annotations

import torch


def orthonormalize(h: torch.Tensor, eps: float | None = None) -> torch.Tensor:
    r"""Orthonormal basis of the column span of each matrix: the Gram-Schmidt basis.

    Householder QR with its columns' signs flipped to make R's diagonal positive, which is the
    Gram-Schmidt basis. The same algorithm runs at every batch size, so a matrix's basis does
    not depend on the batch it comes in (an earlier switch to Gram-Schmidt above 512 matrices,
    with a fixed floor of 1e-300 that is 0 in float32, returned NaN for float32 batches of
    zero fields).

    A column whose Gram-Schmidt remainder is degenerate, :math:`|R_{cc}| \le
    \text{eps}\,\|h_c\|` (zero columns included), yields a zero column, at every batch size.
    The default eps, D times the dtype's machine epsilon, is LAPACK's rank tolerance.

    Args:
        h: (..., D, d) matrices with d <= D.
        eps: relative rank threshold; default ``D * torch.finfo(h.dtype).eps``.

    Returns:
        (..., D, d) matrices with orthonormal (or zero, where degenerate) columns spanning the
        columns of ``h``.
    """
    if eps is None:
        eps = h.shape[-2] * torch.finfo(h.dtype).eps
    q, r = torch.linalg.qr(h)
    diag = torch.diagonal(r, dim1=-2, dim2=-1)  # (..., d)
    sign = torch.sign(diag)
    sign = torch.where(diag.abs() > eps * h.norm(dim=-2), sign, torch.zeros_like(sign))
    return q * sign.unsqueeze(-2)


def principal_angle_sin2(q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
    """Mean sin^2 of the principal angles between two subspaces given by orthonormal bases.

    Args:
        q1: (B, D, d) orthonormal bases.
        q2: (B, D, d) orthonormal bases.

    Returns:
        (B,) mean over the d principal angles of sin^2; 0 for equal spans, 1 for orthogonal.
    """
    s = torch.linalg.svdvals(q1.transpose(-1, -2) @ q2).clamp(max=1.0)
    return (1.0 - s**2).mean(-1)


def singular_value_ratio(h: torch.Tensor) -> torch.Tensor:
    """Smallest over largest singular value of each (D, d) matrix: (B, D, d) -> (B,)."""
    s = torch.linalg.svdvals(h)
    return s[..., -1] / s[..., 0].clamp_min(torch.finfo(h.dtype).tiny)
