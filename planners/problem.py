"""The planning problem: start, goal, joint bounds and goal tolerance, validated on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from .exceptions import InvalidProblemError


def _vector(name: str, v, dim: int | None = None) -> torch.Tensor:
    t = torch.as_tensor(v, dtype=torch.float64).detach().clone()
    if t.dim() != 1 or (dim is not None and t.shape[0] != dim):
        want = f"({dim},)" if dim is not None else "(D,)"
        raise InvalidProblemError(f"{name} must have shape {want}; got {tuple(t.shape)}")
    if not bool(torch.isfinite(t).all()):
        i = int((~torch.isfinite(t)).nonzero()[0])
        raise InvalidProblemError(f"{name}[{i}] is not finite: {t[i].item()}")
    return t


@dataclass(frozen=True)
class PlanningProblem:
    """Plan from ``start`` to within ``tolerance`` of ``goal`` inside the box [lower, upper].

    Attributes:
        start: (D,) start configuration.
        goal: (D,) goal configuration.
        lower: (D,) lower joint bounds.
        upper: (D,) upper joint bounds.
        tolerance: goal tolerance, in the planner's metric (weighted metric for cRRT,
            geodesic distance for mRRT) [configuration units].
        names: optional names of the D coordinates, used in error messages and plots.
    """

    start: torch.Tensor
    goal: torch.Tensor
    lower: torch.Tensor
    upper: torch.Tensor
    tolerance: float
    names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        start = _vector("start", self.start)
        dim = start.shape[0]
        goal = _vector("goal", self.goal, dim)
        lower = _vector("lower", self.lower, dim)
        upper = _vector("upper", self.upper, dim)
        for k, v in (("start", start), ("goal", goal), ("lower", lower), ("upper", upper)):
            object.__setattr__(self, k, v)
        if self.names is not None and len(self.names) != dim:
            raise InvalidProblemError(f"names must have {dim} entries; got {len(self.names)}")
        bad = (lower >= upper).nonzero()
        if len(bad):
            i = int(bad[0])
            raise InvalidProblemError(
                f"lower[{i}]={lower[i].item():.6g} must be < upper[{i}]={upper[i].item():.6g}"
            )
        for k, v in (("start", start), ("goal", goal)):
            out = ((v < lower) | (v > upper)).nonzero()
            if len(out):
                i = int(out[0])
                label = self.names[i] if self.names else f"{k}[{i}]"
                raise InvalidProblemError(
                    f"{k} is outside the bounds at {label}: {v[i].item():.6g} not in "
                    f"[{lower[i].item():.6g}, {upper[i].item():.6g}]"
                )
        tol = self.tolerance
        if not isinstance(tol, (int, float)) or not math.isfinite(tol) or tol <= 0:
            raise InvalidProblemError(f"tolerance must be a finite number > 0; got {tol!r}")

    @property
    def dim(self) -> int:
        """D, the configuration-space dimension."""
        return int(self.start.shape[0])
