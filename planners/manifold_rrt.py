"""mRRT (seed Algorithm 2): RRT whose samples, steps and distances live on a learned manifold."""

from __future__ import annotations

import torch

from torchmanifold import LSML, Projection, Snake, walk

from .base import TreePlanner
from .config import ManifoldRRTConfig
from .evaluation import Evaluator
from .exceptions import InvalidProblemError
from .problem import PlanningProblem


class ManifoldRRT(TreePlanner):
    """Manifold RRT, step by step as seed Algorithm 2.

    Each iteration: RANDOM_POINT (uniform in the bounds, the goal with probability
    ``goal_bias``); PROJECT it onto the learned manifold (a failed projection discards the
    iteration); GEODESIC_D: the tree vertex of least snake length to it; STEP: walk the snake
    from that vertex toward it by geodesic length ``step_size``; EVALUATE the expansion; add the
    vertex if valid; stop when the geodesic distance from the new vertex to the goal is within
    ``tolerance``.

    Args:
        problem: start, goal (both on the manifold), bounds, tolerance (geodesic).
        evaluator: judges each expansion (q_near -> q_new).
        model: the learned manifold.
        config: planner, projection and snake settings.

    Raises:
        InvalidProblemError: the model's D differs from the problem's, or start or goal lies
            farther than ``manifold_tolerance`` from the learned manifold.
    """

    name = "mRRT"

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        model: LSML,
        config: ManifoldRRTConfig | None = None,
    ):
        cfg = config or ManifoldRRTConfig()
        if model.ambient_dim != problem.dim:
            raise InvalidProblemError(
                f"model has D={model.ambient_dim} but the problem has D={problem.dim}"
            )
        self.model = model
        self.projection = Projection(model, cfg.projection)
        self.snake = Snake(model, cfg.snake, cfg.projection)
        ends = torch.stack([problem.start, problem.goal]).to(model.theta.dtype)
        off = self.projection(ends).distance
        limit = cfg.manifold_tolerance or problem.tolerance
        for name, dist in zip(("start", "goal"), off.tolist(), strict=True):
            if dist > limit:
                raise InvalidProblemError(
                    f"{name} is {dist:.4g} from the learned manifold, more than the allowed "
                    f"{limit:.4g} (manifold_tolerance); mRRT needs start and goal on the manifold"
                )
        super().__init__(problem, evaluator, cfg)

    def _target(self, q_rand):
        res = self.projection(q_rand[None])
        return res.points[0] if bool(res.converged[0]) else None

    def _extend(self, target, vertices):
        # STEP walks along the snake that GEODESIC_D relaxed from the chosen vertex
        near = self.snake.nearest(target[None], vertices)
        return int(near.index[0]), walk(near.paths, self.config.step_size).points[0]

    def _goal_distance(self, q):
        return float(self.snake.distance(q[None], self.problem.goal[None])[0])

    def _goal_lower_bound(self, q):
        return float((q - self.problem.goal).norm())  # a geodesic is no shorter than its chord
