"""Frozen, validated planner settings shared by cRRT and mRRT."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from torchmanifold import ProjectionConfig, SnakeConfig

from .exceptions import InvalidConfigError


def _check_positive(name: str, v) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise InvalidConfigError(f"{name} must be a finite number > 0; got {v!r}")


def _check_count(name: str, v, minimum: int = 1) -> None:
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise InvalidConfigError(f"{name} must be an integer >= {minimum}; got {v!r}")


@dataclass(frozen=True)
class RRTConfig:
    """Settings of a tree planner.

    Attributes:
        step_size: dx, the length of each expansion (weighted metric for cRRT, geodesic length
            for mRRT) [configuration units]; see :func:`planners.neighbour_step_size`.
        goal_bias: probability of sampling the goal instead of a random point (0.1 in the paper).
        max_iterations: budget of loop iterations (each draws one random point).
        max_samples: budget of evaluated expansions ("samples" in the paper); None = no cap
            beyond the iteration budget.
        weights: per-coordinate weights w_i of the cRRT metric; None = 1.
        norm: 1 for the paper's metric sum_i w_i |q_i - q'_i| (seed section 3.1), 2 for the
            weighted Euclidean metric sqrt(sum_i w_i^2 (q_i - q'_i)^2), in which a step of dx
            is as long as a geodesic step of mRRT.
        seed: seed of the planner's random stream: same seed, same tree and path.
    """

    step_size: float = 0.1
    goal_bias: float = 0.1
    max_iterations: int = 5000
    max_samples: int | None = None
    weights: tuple[float, ...] | None = None
    norm: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        _check_positive("step_size", self.step_size)
        gb = self.goal_bias
        if isinstance(gb, bool) or not isinstance(gb, (int, float)) or not 0 <= gb <= 1:
            raise InvalidConfigError(f"goal_bias must be in [0, 1]; got {gb!r}")
        _check_count("max_iterations", self.max_iterations)
        if self.max_samples is not None:
            _check_count("max_samples", self.max_samples)
        if self.weights is not None:
            for i, w in enumerate(self.weights):
                if not isinstance(w, (int, float)) or not math.isfinite(w) or w <= 0:
                    raise InvalidConfigError(f"weights[{i}] must be a finite number > 0; got {w!r}")
        if self.norm not in (1, 2):
            raise InvalidConfigError(f"norm must be 1 or 2; got {self.norm!r}")
        _check_count("seed", self.seed, minimum=0)


@dataclass(frozen=True)
class ManifoldRRTConfig(RRTConfig):
    """cRRT settings plus the projection and snake settings of mRRT.

    The defaults are looser than torchmanifold's accuracy defaults: snakes stop at a relative
    length change of 1e-4 and projection steps are capped at 0.25 neighbour scales. On the
    learned sphere of the tests that is 2.4x faster per iteration (17 vs 42 ms) and keeps tree
    vertices within 3e-3 of the true sphere.

    Attributes:
        projection: projection of random points (and snake chords) onto the manifold.
        snake: snakes of GEODESIC_D, STEP and the goal test.
        manifold_tolerance: start and goal must lie within this distance of the learned
            manifold [configuration units]; None means the problem's goal tolerance.
    """

    projection: ProjectionConfig = field(default_factory=lambda: ProjectionConfig(max_step=0.25))
    snake: SnakeConfig = field(default_factory=lambda: SnakeConfig(rtol=1e-4))
    manifold_tolerance: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.manifold_tolerance is not None:
            _check_positive("manifold_tolerance", self.manifold_tolerance)
