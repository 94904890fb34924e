"""Goals as regions (OMPL's GoalRegion): distance, satisfaction, samples; one configuration is one.

What a goal's tolerance means: a goal is satisfied by q when ``distance(q, space) <=
tolerance`` and ``accept(q)`` holds. ``distance`` is the goal's own: a
:class:`ConfigurationGoal` measures it in the planner's space (cRRT: its weighted L1 or L2
metric; mRRT: the geodesic, a snake length), so its tolerance is a distance in the space the
planner steps in, the same units as the step size. A task-space goal may measure in its own
units (e.g. metres of end-effector error) and ignore the space.

How a found path ends: at the vertex that satisfies the goal the planner connects to the
goal's own :meth:`Goal.configuration` (where it has one) by steps judged like every edge; the
edge that arrives there must also pass :meth:`Goal.check_arrival` (e.g. the support phase a
rollout ends in). The path's last vertex is then the goal configuration itself.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import torch

from .exceptions import InvalidProblemError
from .space import Space
from .stream import RandomStream


class Goal(ABC):
    """A goal region of a planning problem.

    A planner grows toward :meth:`sample` with probability ``goal_bias`` and stops at the first
    vertex that satisfies the goal. The test runs in three stages, cheapest first:
    :meth:`lower_bound` <= tolerance, then :meth:`distance` <= tolerance, then :meth:`accept`
    (extra acceptance, such as a task's end support phase).

    Points are (D,) float64 NumPy arrays (the planner loop's type); a goal must not write into
    them. Subclasses implement :meth:`distance` and :meth:`sample`, and may override
    :meth:`lower_bound` and :meth:`accept`.

    Args:
        tolerance: the largest satisfying :meth:`distance` [the goal's units], > 0.
    """

    configuration_units: bool = False
    """Whether :attr:`tolerance` is in the planner's configuration units (a distance in its
    space), so that it may also bound how far start and goal lie from a manifold."""

    def __init__(self, tolerance: float) -> None:
        tol = tolerance
        if (
            isinstance(tol, bool)
            or not isinstance(tol, (int, float))
            or not math.isfinite(tol)
            or tol <= 0
        ):
            raise InvalidProblemError(f"tolerance must be a finite number > 0; got {tol!r}")
        self.tolerance = float(tol)

    @abstractmethod
    def distance(self, q: np.ndarray, space: Space) -> float:
        """Distance of q (D,) from the goal region; 0 inside it."""

    def lower_bound(self, q: np.ndarray, space: Space) -> float:
        """A cheap lower bound of :meth:`distance` (default: the distance itself). The planner
        keeps the vertex of least bound as the end of an unsuccessful path."""
        return self.distance(q, space)

    def screen(self, q: np.ndarray, space: Space) -> float:
        """An estimate of :meth:`lower_bound` within a relative 1e-12 of it (default: the
        bound itself). The planner computes the bound only where the estimate says that it
        could beat the best vertex or meet the tolerance, so a cheap estimate saves time
        without changing any result."""
        return self.lower_bound(q, space)

    def accept(self, q: np.ndarray) -> bool:
        """Extra acceptance beyond the distance (default: always)."""
        return True

    def check_arrival(self, evaluation: object) -> str:
        """Judge the edge that arrives at :meth:`configuration` from what the evaluator
        reported about it (its own result object for that one expansion, or None where the
        evaluator failed): "ok", or why the arrival does not count (default: "ok")."""
        return "ok"

    def is_satisfied(self, q: np.ndarray, space: Space) -> bool:
        """q lies within tolerance of the goal and is accepted."""
        tol = self.tolerance
        return (
            self.lower_bound(q, space) <= tol
            and self.distance(q, space) <= tol
            and bool(self.accept(q))
        )

    @abstractmethod
    def sample(self, rng: RandomStream) -> np.ndarray:
        """A configuration (D,) in the goal region, for the planner's goal bias. Draw any
        randomness from ``rng`` (the planner's stream), so that runs repeat and replay."""

    def configuration(self) -> np.ndarray | None:
        """The goal's one configuration (D,) where it has one, else None (plots, checks)."""
        return None


class ConfigurationGoal(Goal):
    """Reach within ``tolerance`` of one configuration, in the planner's space distance.

    Args:
        q: (D,) the goal configuration.
        tolerance: the goal tolerance in the planner's metric (cRRT: its weighted L1/L2 metric;
            mRRT: geodesic length) [configuration units].
        accept: optional extra acceptance ``accept(q: (D,) ndarray) -> bool``; None accepts
            everything within tolerance.
        arrival: optional judge of the edge arriving at q, ``arrival(evaluation) -> str``
            ("ok" or why not) given the evaluator's result for that edge (e.g. the end support
            of a task: :class:`robots.sim.support.EndSupport`); None accepts every valid edge.
    """

    configuration_units = True

    def __init__(
        self,
        q,
        tolerance: float,
        accept: Callable[[np.ndarray], bool] | None = None,
        arrival: Callable[[object], str] | None = None,
    ) -> None:
        super().__init__(tolerance)
        t = torch.as_tensor(q, dtype=torch.float64).detach().cpu()
        if t.dim() != 1:
            raise InvalidProblemError(f"goal must have shape (D,); got {tuple(t.shape)}")
        if not bool(torch.isfinite(t).all()):
            i = int((~torch.isfinite(t)).nonzero()[0])
            raise InvalidProblemError(f"goal[{i}] is not finite: {t[i].item()}")
        for name, f in (("accept", accept), ("arrival", arrival)):
            if f is not None and not callable(f):
                raise InvalidProblemError(f"{name} must be callable; got {type(f).__name__}")
        self.q = t.numpy().copy()
        self._accept = accept
        self._arrival = arrival

    def distance(self, q, space):
        return space.distance(q, self.q)

    def lower_bound(self, q, space):
        return space.lower_bound(q, self.q)

    def screen(self, q, space):
        return space.screen(q, self.q)

    def accept(self, q):
        return True if self._accept is None else bool(self._accept(q.copy()))

    def check_arrival(self, evaluation):
        return "ok" if self._arrival is None else str(self._arrival(evaluation))

    def sample(self, rng):
        return self.q.copy()

    def configuration(self):
        return self.q.copy()

    def __repr__(self) -> str:
        return f"ConfigurationGoal(q={self.q.tolist()}, tolerance={self.tolerance})"
