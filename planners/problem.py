"""The planning problem: start, goal, joint bounds and goal tolerance, validated on construction."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from .exceptions import InvalidProblemError
from .goals import ConfigurationGoal, Goal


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
    """Plan from ``start`` into a goal region inside the box [lower, upper].

    The goal is a :class:`~planners.goals.Goal`; a (D,) configuration with a ``tolerance`` is
    the shortcut for ``ConfigurationGoal(goal, tolerance)``, which is satisfied within
    ``tolerance`` in the planner's space distance (cRRT: its weighted metric; mRRT: the
    geodesic) [configuration units].

    Attributes:
        start: (D,) start configuration.
        goal: the goal; after construction always a :class:`Goal`.
        lower: (D,) lower joint bounds.
        upper: (D,) upper joint bounds.
        tolerance: the goal's tolerance (taken from the goal when it is a :class:`Goal`).
        names: optional names of the D coordinates, used in error messages and plots.
    """

    start: torch.Tensor
    goal: Goal | torch.Tensor
    lower: torch.Tensor
    upper: torch.Tensor
    tolerance: float | None = None
    names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        start = _vector("start", self.start)
        dim = start.shape[0]
        if isinstance(self.goal, Goal):
            goal = self.goal
            if self.tolerance is not None and self.tolerance != goal.tolerance:
                raise InvalidProblemError(
                    f"tolerance {self.tolerance!r} differs from the goal's {goal.tolerance!r}; "
                    "give the tolerance to the goal only"
                )
        else:
            q = _vector("goal", self.goal, dim)
            tol = self.tolerance
            if tol is None:
                raise InvalidProblemError("a configuration goal needs a tolerance")
            if isinstance(tol, bool) or not isinstance(tol, (int, float)):
                raise InvalidProblemError(f"tolerance must be a finite number > 0; got {tol!r}")
            goal = ConfigurationGoal(q, tol)
        lower = _vector("lower", self.lower, dim)
        upper = _vector("upper", self.upper, dim)
        for k, v in (("start", start), ("goal", goal), ("lower", lower), ("upper", upper)):
            object.__setattr__(self, k, v)
        object.__setattr__(self, "tolerance", goal.tolerance)
        gq = goal.configuration()
        if gq is not None and gq.shape != (dim,):
            raise InvalidProblemError(f"goal must have shape ({dim},); got {tuple(gq.shape)}")
        if self.names is not None and len(self.names) != dim:
            raise InvalidProblemError(f"names must have {dim} entries; got {len(self.names)}")
        bad = (lower >= upper).nonzero()
        if len(bad):
            i = int(bad[0])
            raise InvalidProblemError(
                f"lower[{i}]={lower[i].item():.6g} must be < upper[{i}]={upper[i].item():.6g}"
            )
        span = upper - lower
        if not bool(torch.isfinite(span).all()):
            i = int((~torch.isfinite(span)).nonzero()[0])
            raise InvalidProblemError(
                f"upper[{i}] - lower[{i}] overflows to {span[i].item()}: the box must have a "
                "finite span (random samples are lower + u * span)"
            )
        ends = [("start", start)]
        if gq is not None:
            ends.append(("goal", torch.from_numpy(gq)))
        for k, v in ends:
            out = ((v < lower) | (v > upper)).nonzero()
            if len(out):
                i = int(out[0])
                label = self.names[i] if self.names else f"{k}[{i}]"
                raise InvalidProblemError(
                    f"{k} is outside the bounds at {label}: {v[i].item():.6g} not in "
                    f"[{lower[i].item():.6g}, {upper[i].item():.6g}]"
                )

    @property
    def goal_configuration(self) -> torch.Tensor | None:
        """(D,) the goal's configuration where it has one (a configuration goal), else None."""
        gq = self.goal.configuration()
        return None if gq is None else torch.from_numpy(gq)

    @property
    def dim(self) -> int:
        """D, the configuration-space dimension."""
        return int(self.start.shape[0])
