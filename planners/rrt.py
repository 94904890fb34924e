"""cRRT: the classic RRT with a weighted L1 metric, straight-line steering and goal bias."""

from __future__ import annotations

import torch

from .base import TreePlanner
from .config import RRTConfig
from .evaluation import Evaluator
from .problem import PlanningProblem


class RRT(TreePlanner):
    r"""Classic RRT (seed section 3.1).

    Samples uniformly in the joint bounds (the goal with probability ``goal_bias``); the nearest
    vertex is the one of least :math:`d(q, q') = \sum_i w_i |q_i - q'_i|` (or its Euclidean
    counterpart with ``norm=2``); the tree grows from it
    toward the sample by ``step_size`` in that metric (or to the sample if closer); the run stops
    once a new vertex is within ``tolerance`` of the goal in the same metric.

    Args:
        problem: start, goal, bounds, tolerance.
        evaluator: judges each expansion (q_near -> q_new).
        config: step size, goal bias, budgets, weights, seed.
    """

    name = "cRRT"

    def __init__(
        self, problem: PlanningProblem, evaluator: Evaluator, config: RRTConfig | None = None
    ):
        super().__init__(problem, evaluator, config or RRTConfig())
        w = self.config.weights
        self._w = (
            torch.ones(problem.dim, dtype=torch.float64)
            if w is None
            else torch.tensor(w, dtype=torch.float64)
        )

    def distance(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        """Weighted L1 (or, with ``norm=2``, Euclidean) metric: (N, D), (N, D) or (D,) -> (N,)."""
        diff = (a - b).abs() * self._w
        return diff.sum(-1) if self.config.norm == 1 else diff.norm(dim=-1)

    def _target(self, q_rand):
        return q_rand

    def _extend(self, target, vertices):
        dist = self.distance(vertices, target)
        i = int(dist.argmin())
        d, q_near = float(dist[i]), vertices[i]
        if d <= self.config.step_size:
            return i, target.clone()
        return i, q_near + (self.config.step_size / d) * (target - q_near)

    def _goal_distance(self, q):
        return float(self.distance(q, self.problem.goal))
