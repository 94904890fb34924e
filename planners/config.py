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
        seed: seed of the planner's random stream, 0 <= seed < 2**63: same seed, same tree
            and path.
        max_time_s: wall-time budget of one solve [s], checked once per iteration (status
            ``time_limit``); None = no time budget. One evaluation is not interrupted: to bound
            it, wrap the evaluator in :class:`planners.TimeoutEvaluator`.
        nearest_index: how the nearest vertex is found: "kdtree" (an incremental KD-tree as
            candidate filter, sublinear in the tree size, where the space has one), "linear"
            (the reference scan) or "auto", the default (the one measured faster for the
            space: the KD-tree in front of mRRT's snakes on the compiled path, the linear
            screen for cRRT). All give the same answers, ties included
            (:mod:`planners.nearest`), so the same trees.
        shortcut: shortcut a found path after the solve (:func:`planners.shortcut_path`),
            with this many attempts; 0 (the default) leaves the path as grown.
    """

    step_size: float = 0.1
    goal_bias: float = 0.1
    max_iterations: int = 5000
    max_samples: int | None = None
    weights: tuple[float, ...] | None = None
    norm: int = 1
    seed: int = 0
    max_time_s: float | None = None
    nearest_index: str = "auto"
    shortcut: int = 0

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
        if self.seed >= 2**63:
            raise InvalidConfigError(f"seed must be an integer in [0, 2**63); got {self.seed!r}")
        if self.max_time_s is not None:
            _check_positive("max_time_s", self.max_time_s)
        if self.nearest_index not in ("auto", "kdtree", "linear"):
            raise InvalidConfigError(
                f"nearest_index must be 'auto', 'kdtree' or 'linear'; got {self.nearest_index!r}"
            )
        _check_count("shortcut", self.shortcut, minimum=0)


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
            manifold [configuration units]; None means the problem's goal tolerance where it
            is in configuration units (a configuration goal), else ``step_size`` (a
            task-space goal's tolerance is in its own units, e.g. metres).
        backend: how the manifold is computed: "torch" (torchmanifold's modules, the
            reference), "compiled" (``torchmanifold.compiled``; an error where unavailable) or
            "auto", the default (compiled when the model is on the CPU in float64 and the
            compiled backend is available, else torch). Both build the same trees on recorded
            kick queries (``tests/torchmanifold/test_compiled.py``); vertices agree to rounding.
        sampling: where random points come from. "box" (seed Algorithm 2): uniform in the
            problem's bounds. "manifold" (opt-in, departs from Algorithm 2): a random training
            point of the model plus Gaussian tangent noise, projected; fewer projections fail,
            but the samples follow the training data's density instead of the box's.
        sampling_noise: standard deviation of the tangent noise of ``sampling="manifold"``
            [configuration units]; None = the model's neighbour scale.
    """

    projection: ProjectionConfig = field(default_factory=lambda: ProjectionConfig(max_step=0.25))
    snake: SnakeConfig = field(default_factory=lambda: SnakeConfig(rtol=1e-4))
    manifold_tolerance: float | None = None
    backend: str = "auto"
    sampling: str = "box"
    sampling_noise: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.manifold_tolerance is not None:
            _check_positive("manifold_tolerance", self.manifold_tolerance)
        if self.backend not in BACKENDS:
            raise InvalidConfigError(f"backend must be one of {BACKENDS}; got {self.backend!r}")
        if self.sampling not in SAMPLINGS:
            raise InvalidConfigError(f"sampling must be one of {SAMPLINGS}; got {self.sampling!r}")
        if self.sampling_noise is not None:
            _check_positive("sampling_noise", self.sampling_noise)


BACKENDS = ("torch", "compiled", "auto")
SAMPLINGS = ("box", "manifold")
