"""cRRT: the classic RRT with a weighted L1 metric, straight-line steering and goal bias."""

from __future__ import annotations

import numpy as np
import torch

from .base import TreePlanner
from .config import RRTConfig
from .evaluation import Evaluator
from .problem import PlanningProblem
from .space import Space, VectorSpace
from .stream import RandomStream


class RRT(TreePlanner):
    r"""Classic RRT (seed section 3.1).

    Samples uniformly in the joint bounds (the goal's sample with probability ``goal_bias``);
    the nearest vertex is the one of least :math:`d(q, q') = \sum_i w_i |q_i - q'_i|` (or its
    Euclidean counterpart with ``norm=2``); the tree grows from it toward the sample by
    ``step_size`` in that metric (or to the sample if closer); the run stops once a new vertex
    satisfies the goal (for a configuration goal: within ``tolerance`` in the same metric).

    Args:
        problem: start, goal, bounds.
        evaluator: judges each expansion (q_near -> q_new).
        config: step size, goal bias, budgets, weights, seed.
        stream: the random stream (default: seeded by ``config.seed``).
        space: the space (default: ``VectorSpace(config.weights or 1, config.norm)``).
    """

    name = "cRRT"

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        config: RRTConfig | None = None,
        stream: RandomStream | None = None,
        space: Space | None = None,
    ):
        super().__init__(problem, evaluator, config or RRTConfig(), stream, space)

    def _make_space(self) -> VectorSpace:
        cfg = self.config
        w = np.ones(self.problem.dim) if cfg.weights is None else np.asarray(cfg.weights, float)
        return VectorSpace(w, cfg.norm)

    def distance(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        """Weighted L1 (or, with ``norm=2``, Euclidean) metric: (N, D), (N, D) or (D,) -> (N,)."""
        return self.space.distances_torch(a.to(torch.float64), b.to(torch.float64))
