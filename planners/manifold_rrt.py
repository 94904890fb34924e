"""mRRT (seed Algorithm 2): RRT whose samples, steps and distances live on a learned manifold."""

from __future__ import annotations

import numpy as np

from torchmanifold import LSML

from .base import TreePlanner
from .config import ManifoldRRTConfig
from .evaluation import Evaluator
from .exceptions import InvalidConfigError, InvalidProblemError
from .problem import PlanningProblem
from .space import ManifoldSpace, lsml_space
from .stream import RandomStream


class ManifoldRRT(TreePlanner):
    """Manifold RRT, step by step as seed Algorithm 2.

    Each iteration: RANDOM_POINT (uniform in the bounds, the goal's sample with probability
    ``goal_bias``); PROJECT it onto the learned manifold (a failed projection discards the
    iteration); GEODESIC_D: the tree vertex of least geodesic (snake) length to it; STEP: walk
    the snake from that vertex toward it by geodesic length ``step_size``; EVALUATE the
    expansion; add the vertex if valid; stop when the new vertex satisfies the goal (for a
    configuration goal: geodesic distance within ``tolerance``).

    The geometry comes from a :class:`~planners.space.ManifoldSpace`: by default the LSML
    space of ``model`` for ``config.backend``; pass ``space`` to plan on another.

    With ``config.sampling="manifold"`` (opt-in) RANDOM_POINT is replaced: a random training
    point of the model, moved by Gaussian noise in its tangent plane (standard deviation
    ``config.sampling_noise``), is projected. This departs from Algorithm 2: samples follow
    the demonstrations' density rather than the box's, and fewer projections fail.

    Args:
        problem: start, goal (both on the manifold), bounds.
        evaluator: judges each expansion (q_near -> q_new).
        model: the learned manifold.
        config: planner, projection and snake settings.
        stream: the random stream (default: seeded by ``config.seed``).
        space: the manifold space (default: ``lsml_space(model, ..., config.backend)``).

    Raises:
        InvalidProblemError: the model's D differs from the problem's, or start or the goal's
            configuration lies farther than ``manifold_tolerance`` from the manifold (None:
            the goal's tolerance where it is in configuration units, else ``step_size``).
    """

    name = "mRRT"

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        model: LSML,
        config: ManifoldRRTConfig | None = None,
        stream: RandomStream | None = None,
        space: ManifoldSpace | None = None,
    ):
        cfg = config or ManifoldRRTConfig()
        if model.ambient_dim != problem.dim:
            raise InvalidProblemError(
                f"model has D={model.ambient_dim} but the problem has D={problem.dim}"
            )
        if space is None:
            space = lsml_space(model, cfg.projection, cfg.snake, cfg.backend)
        elif not isinstance(space, ManifoldSpace):
            raise InvalidConfigError(f"space must be a ManifoldSpace; got {type(space).__name__}")
        self.model = model
        super().__init__(problem, evaluator, cfg, stream, space)
        ends = [("start", problem.start.numpy())]
        gq = problem.goal.configuration()
        if gq is not None:
            ends.append(("goal", gq))
        limit = cfg.manifold_tolerance
        if limit is None:  # the goal's tolerance only where it is a distance in this space
            limit = problem.tolerance if problem.goal.configuration_units else cfg.step_size
        off = _off_manifold(space, np.stack([e for _, e in ends]))
        for (name, _), dist in zip(ends, off, strict=True):
            if dist > limit:
                raise InvalidProblemError(
                    f"{name} is {dist:.4g} from the learned manifold, more than the allowed "
                    f"{limit:.4g} (manifold_tolerance); mRRT needs start and goal on the manifold"
                )
        if cfg.sampling == "manifold":
            self._anchors = space.anchors
            noise = cfg.sampling_noise
            self._noise = float(model.neighbour_scale) if noise is None else noise

    def _random_point(self) -> np.ndarray:
        if self.config.sampling == "box":
            return super()._random_point()
        rng = self.stream
        a = self._anchors[min(int(rng.random() * len(self._anchors)), len(self._anchors) - 1)]
        basis = self.space.tangent_basis(a)  # (D, d)
        return a + basis @ (self._noise * rng.normal(basis.shape[1]))


def _off_manifold(space: ManifoldSpace, x: np.ndarray) -> list[float]:
    """Distances of points (N, D) from their projections onto the space's manifold."""
    batched = getattr(space, "projection_distance", None)
    if batched is not None:  # the torch space: one batched projection, as before
        return [float(v) for v in batched(x)]
    return [float(np.linalg.norm(space.project(p)[0] - p)) for p in x]
