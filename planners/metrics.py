"""The paper's path metrics: path length in vertices and smoothness as cubic-fit nRMSE."""

from __future__ import annotations

import torch

from .exceptions import PlannerError


def smoothness_nrmse(path: torch.Tensor, scale: torch.Tensor | None = None) -> float:
    r"""Mean normalised RMSE of a cubic polynomial fitted to each joint of a path.

    Each joint's values q_j(s) over the path parameter s in [0, 1] (vertices equally spaced,
    as the path is a sequence of expansions) are fitted by least squares with a cubic
    :math:`p_j(s)`; :math:`\mathrm{nRMSE}_j = \sqrt{\mathrm{mean}_s (q_j - p_j)^2} / r_j`, where
    :math:`r_j` is the joint's range over the path (max - min), or ``scale[j]`` if given (e.g.
    the joint-limit range). Joints that do not move (r_j = 0) are left out. Paths of 4 or fewer
    vertices are fitted exactly and score 0.

    Args:
        path: (T, D) path.
        scale: optional (D,) normalisers.

    Returns:
        The mean of nRMSE_j over moving joints (0 if none moves).
    """
    if path.dim() != 2:
        raise PlannerError(f"path must have shape (T, D); got {tuple(path.shape)}")
    t = path.shape[0]
    if t <= 4:
        return 0.0
    p = path.to(torch.float64)
    s = torch.linspace(0, 1, t, dtype=torch.float64)
    basis = torch.stack([s**0, s, s**2, s**3], 1)  # (T, 4)
    coef = torch.linalg.lstsq(basis, p).solution  # (4, D)
    rmse = (p - basis @ coef).square().mean(0).sqrt()  # (D,)
    r = (p.max(0).values - p.min(0).values) if scale is None else scale.to(torch.float64)
    moving = r > 0
    if not bool(moving.any()):
        return 0.0
    return float((rmse[moving] / r[moving]).mean())
