"""What a planner returns: status, path, tree and the paper's metrics, never an exception."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from enum import Enum

import torch


class PlanStatus(str, Enum):
    """How a planning run ended.

    ``success``: the path reaches the goal. ``iteration_limit``, ``sample_limit``,
    ``time_limit`` (the timeout): that budget ran out first. ``approximate_solution``: a
    budget ran out (``PlanResult.stopped_by`` says which) and the path ends at the vertex
    closest to the goal, closer than the start (only where the solve was asked for
    approximate solutions). ``invalid_start`` / ``invalid_goal``: the evaluator's state check
    refused the start or the goal configuration, and no tree was grown.
    """

    SUCCESS = "success"
    ITERATION_LIMIT = "iteration_limit"
    SAMPLE_LIMIT = "sample_limit"
    TIME_LIMIT = "time_limit"
    APPROXIMATE_SOLUTION = "approximate_solution"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"


@dataclass
class PlanMetrics:
    """The metrics of seed Table 1 plus timing.

    Attributes:
        path_length: vertices on the path from start to the last vertex (start included).
        n_samples: evaluated expansions (valid and invalid), the paper's "number of samples".
        tree_size: vertices in the tree, root included.
        n_invalid: expansions the evaluator judged invalid.
        smoothness: mean nRMSE of cubic fits per joint (see :func:`smoothness_nrmse`).
        iterations: loop iterations run.
        n_projection_failures: random points whose projection did not converge (mRRT only).
        n_degenerate: iterations whose step had zero length (sample on a tree vertex).
        wall_time_s: total planning time [s].
        evaluator_time_s: time spent inside the evaluator [s].
        n_connections: connections tried from a vertex that passed the goal test to the goal
            configuration (their evaluated steps are counted in ``n_samples``).
        n_connection_failures: those that failed (the search went on).
    """

    path_length: int
    n_samples: int
    tree_size: int
    n_invalid: int
    smoothness: float
    iterations: int
    n_projection_failures: int
    n_degenerate: int
    wall_time_s: float
    evaluator_time_s: float
    n_connections: int = 0
    n_connection_failures: int = 0

    @property
    def overhead_s(self) -> float:
        """Planner time outside the evaluator [s]."""
        return self.wall_time_s - self.evaluator_time_s


@dataclass
class PlanResult:
    """A planning run.

    Attributes:
        status: how it ended; ``success`` means the path reaches the goal (see ``end``).
        path: (T, D) vertices from the start to the goal configuration (when unsuccessful, to
            the vertex of least goal lower bound: the chord distance for mRRT).
        vertices: (V, D) tree vertices in insertion order; vertices[0] is the start.
        parents: (V,) long, parent index of each vertex (-1 for the root).
        goal_distance: distance from the path's end to the goal in the planner's metric.
        metrics: the paper's metrics and timing.
        invalid_reasons: count of each reason of the invalid expansions.
        planner: "cRRT" or "mRRT".
        end: how the path ends: "connected" (its last vertex is the goal configuration,
            reached by a judged connection from a vertex within tolerance), "within
            tolerance" (a goal without a configuration: the last vertex satisfies it),
            "connection failed" (unsuccessful: vertices met the tolerance but no connection
            to the goal passed) or "not reached" (unsuccessful: none met the tolerance).
    """

    status: PlanStatus
    path: torch.Tensor
    vertices: torch.Tensor
    parents: torch.Tensor
    goal_distance: float
    metrics: PlanMetrics
    invalid_reasons: Counter = field(default_factory=Counter)
    planner: str = ""
    end: str = "not reached"
    stopped_by: PlanStatus | None = None
    shortcut: object | None = None

    @property
    def success(self) -> bool:
        return self.status is PlanStatus.SUCCESS

    @property
    def stop_reason(self) -> str:
        """Why the run ended, in one sentence; for a run that added no vertex, what every
        iteration ran into (projection failures, degenerate steps, the evaluator's reasons,
        ``outside bounds`` for steps that left the sampling box)."""
        m = self.metrics
        if self.success:
            return f"reached the goal after {m.iterations} iterations"
        if self.status in (PlanStatus.INVALID_START, PlanStatus.INVALID_GOAL):
            why = "; ".join(self.invalid_reasons) or "refused"
            return f"not started: the {self.status.value.split('_')[1]} is invalid ({why})"
        status = self.stopped_by if self.stopped_by is not None else self.status
        ended = {
            PlanStatus.ITERATION_LIMIT: f"the iteration limit ({m.iterations})",
            PlanStatus.SAMPLE_LIMIT: f"the sample limit ({m.n_samples})",
            PlanStatus.TIME_LIMIT: "the time limit",  # no timing: records stay reproducible
        }.get(status, str(status))
        if m.tree_size > 1:
            return (
                f"stopped at {ended} with {m.tree_size} vertices, {self.goal_distance:.4g} from "
                "the goal"
            )
        causes = [
            f"{m.n_projection_failures} random points did not project onto the manifold",
            f"{m.n_degenerate} steps had zero length",
        ]
        counts = (m.n_projection_failures, m.n_degenerate)
        causes = [c for c, n in zip(causes, counts, strict=True) if n]
        causes += [f"{n} expansions were invalid ({r})" for r, n in self.invalid_reasons.items()]
        return f"no progress: stopped at {ended} without adding a vertex; " + (
            "; ".join(causes) if causes else "no iteration ran"
        )
