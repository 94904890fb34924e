"""Small batched linear-algebra helpers: orthonormal frames and principal angles."""

from __future__ import annotations

import torch


def orthonormalize(h: torch.Tensor, eps: float = 1e-300) -> torch.Tensor:
    """Orthonormal basis of the column span of each matrix: the Gram-Schmidt basis.

    Small batches use Householder QR with its columns' signs flipped to make R's diagonal
    positive, which is the Gram-Schmidt basis; large batches run modified Gram-Schmidt, which
    is faster there. Both give the same basis up to rounding, so results do not depend on the
    batch size.

    Args:
        h: (..., D, d) matrices with d <= D.
        eps: floor on column norms in Gram-Schmidt; a degenerate column yields a zero column.

    Returns:
        (..., D, d) matrices with orthonormal columns spanning the columns of ``h``.
    """
    if h[..., 0, 0].numel() <= 512:
        q, r = torch.linalg.qr(h)
        return q * torch.sign(torch.diagonal(r, dim1=-2, dim2=-1)).unsqueeze(-2)
    cols: list[torch.Tensor] = []
    for c in range(h.shape[-1]):
        v = h[..., c]
        for q in cols:
            v = v - (q * v).sum(-1, keepdim=True) * q
        cols.append(v / v.norm(dim=-1, keepdim=True).clamp_min(eps))
    return torch.stack(cols, dim=-1)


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
