"""The EXTEND step of the tree planners: one step of a tree toward a target, judged and added.

:class:`Extender` holds what a step needs (space, evaluator, bounds, step size) and the run's
counters (:class:`Counters`); :meth:`Extender.extend` returns trapped / advanced / reached as
OMPL's RRT-Connect does.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import torch

from .evaluation import Evaluator, GuardedEvaluation, evaluate_guarded
from .goals import Goal
from .space import Space
from .tree import Tree


class Extension(str, Enum):
    """The outcome of one extension (OMPL's GrowState)."""

    TRAPPED = "trapped"
    ADVANCED = "advanced"
    REACHED = "reached"


@dataclass
class Counters:
    """The counts of a run that :class:`~planners.PlanMetrics` reports.

    Attributes:
        n_samples: evaluated expansions.
        n_invalid: expansions judged invalid (or outside the bounds).
        n_degenerate: steps of zero length (the target lay on a tree vertex).
        n_projection_failures: random points whose target could not be made (mRRT).
        eval_time: seconds inside the evaluator.
        reasons: why expansions were invalid, counted.
    """

    n_samples: int = 0
    n_invalid: int = 0
    n_degenerate: int = 0
    n_projection_failures: int = 0
    eval_time: float = 0.0
    reasons: Counter = field(default_factory=Counter)

    def invalid(self, reason: str) -> None:
        """Count one invalid expansion and its reason."""
        self.n_invalid += 1
        self.reasons[reason] += 1


@dataclass(slots=True)
class Step:
    """The outcome of :meth:`Extender.extend`.

    Attributes:
        state: trapped, advanced or reached.
        index: the new vertex's index (-1 when trapped).
        distance: the distance from the nearest vertex to the target.
        evaluation: the evaluation of the edge (None where none ran).
        point: (D,) the new vertex, an array of its own (the tree holds another copy); None
            when trapped.
    """

    state: Extension
    index: int = -1
    distance: float = 0.0
    evaluation: GuardedEvaluation | None = None
    point: np.ndarray | None = None


class Extender:
    """One step of a tree toward a target: nearest vertex, steer by ``dx``, drop a step of
    zero length (``tiny``), check the bounds, evaluate the edge in the direction the robot moves
    (toward the root for a goal tree), and add the new vertex.

    An edge that arrives at a goal tree's root must also pass the goal's
    :meth:`~planners.Goal.check_arrival`.

    Args:
        space: the planner's space.
        evaluator: judges each edge.
        goal: the problem's goal (its arrival check).
        lower: (D,) lower bounds; upper: (D,) upper bounds.
        dx: step size [configuration units].
        tiny: a step with no coordinate change above this is of zero length.
        counters: the run's counters, updated in place.
        land_on_target: a step to a target within ``dx`` lands on the target itself (RRT-Connect);
            False steers there as any step (the single-tree planners).
    """

    def __init__(
        self,
        space: Space,
        evaluator: Evaluator,
        goal: Goal,
        lower: np.ndarray,
        upper: np.ndarray,
        dx: float,
        tiny: float,
        counters: Counters,
        land_on_target: bool,
    ) -> None:
        from . import step_kernels  # Numba, imported where a planner runs

        self.space, self.evaluator, self.goal = space, evaluator, goal
        self.lower = np.ascontiguousarray(lower, dtype=np.float64)
        self.upper = np.ascontiguousarray(upper, dtype=np.float64)
        self.dx, self.tiny = dx, float(tiny)
        self.counters = counters
        self.land_on_target = land_on_target
        self._degenerate, self._outside = step_kernels.DEGENERATE, step_kernels.OUTSIDE
        step_kernels.classify(self.lower, self.upper, self.lower, self.upper, self.tiny)  # compile

    def extend(self, tree: Tree, target: np.ndarray) -> Step:
        """One step of ``tree`` toward ``target`` (D,)."""
        c, dx = self.counters, self.dx
        nodes = tree.vertices
        near = tree.nearest(target)
        reached = near.distance <= dx
        q_new, verdict = self.space.steer_and_check(
            near, nodes, target, dx, self.land_on_target, self.lower, self.upper, self.tiny
        )
        if verdict == self._degenerate:
            c.n_degenerate += 1
            return Step(Extension.TRAPPED, -1, near.distance)
        c.n_samples += 1
        if verdict == self._outside:
            c.invalid("outside bounds")
            return Step(Extension.TRAPPED, -1, near.distance)
        q_near = nodes[near.index]
        a, b = (q_new, q_near) if tree.toward_root else (q_near, q_new)
        ev = evaluate_guarded(  # (1, D) copies: the evaluator cannot write into the tree
            self.evaluator,
            torch.from_numpy(np.array(a, ndmin=2)),
            torch.from_numpy(np.array(b, ndmin=2)),
        )
        c.eval_time += ev.seconds
        if not ev.flags[0]:
            c.invalid(ev.reasons[0])
            return Step(Extension.TRAPPED, -1, near.distance, ev)
        if tree.toward_root and near.index == 0:  # this edge arrives at the goal
            why = self.goal.check_arrival(ev.result)
            if why != "ok":
                c.invalid(f"goal arrival: {why}")
                return Step(Extension.TRAPPED, -1, near.distance, ev)
        i = tree.add(q_new, near.index)
        state = Extension.REACHED if reached else Extension.ADVANCED
        return Step(state, i, near.distance, ev, q_new)
