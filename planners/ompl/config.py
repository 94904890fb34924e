"""Frozen, validated settings of the OMPL planners (no OMPL import)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..exceptions import InvalidConfigError


def _positive(name: str, v) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise InvalidConfigError(f"{name} must be a finite number > 0; got {v!r}")


def _count(name: str, v, minimum: int = 1) -> None:
    if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
        raise InvalidConfigError(f"{name} must be an integer >= {minimum}; got {v!r}")


@dataclass(frozen=True)
class OMPLConfig:
    """Settings of an OMPL planner run through :class:`planners.ompl.OMPLPlanner`.

    The metric is the weighted Euclidean one, sqrt(sum_i w_i^2 (q_i - q'_i)^2) (cRRT's
    ``norm=2``): OMPL plans in the scaled coordinates y_i = w_i q_i, where its own Euclidean
    metric and straight-line interpolation are exactly that metric and cRRT's segments.

    Attributes:
        step_size: OMPL's ``range``, the longest expansion [configuration units, the weighted
            metric]; cRRT's ``step_size``. A planner whose motions may be longer (KPIECE1's goal
            samples and its box of near samples, PRM's edges) has each such motion judged as
            equal straight steps of at most this length.
        goal_bias: probability of sampling the goal, for planners that have one (RRT,
            KPIECE1); OMPL's default is 0.05, cRRT's 0.1.
        max_iterations: budget of planner-loop iterations, counted as evaluations of the
            termination condition (OMPL's planners evaluate it once per loop iteration); an
            iteration budget, unlike a time budget, repeats exactly.
        max_samples: budget of evaluated expansions; None = only the iteration budget.
        weights: per-coordinate weights w_i of the metric; None = 1.
        seed: seed of the run, 0 <= seed < 2**63. OMPL's random numbers come from its
            process-wide generator, reseeded from this before every solve (see
            :class:`~planners.ompl.OMPLPlanner`); goal samples come from the planners'
            :class:`~planners.RandomStream` of this seed.
        max_time_s: wall-time budget of one solve [s]; None = none. A run that ends by it
            does not repeat exactly.
        delta: the projected planners' step of the discrete geodesic (OMPL's ``delta``): each
            expansion walks toward its target in steps of this length, each projected onto
            the constraint, and every step is one straight edge judged by the evaluator
            [configuration units]; None = min(0.05, step_size / 2).
        lambda_: the projected planners' bound on a geodesic's length, at most ``lambda_``
            times the distance of its ends (OMPL's ``lambda``), > 1.
    """

    step_size: float = 0.1
    goal_bias: float = 0.1
    max_iterations: int = 5000
    max_samples: int | None = None
    weights: tuple[float, ...] | None = None
    seed: int = 0
    max_time_s: float | None = None
    delta: float | None = None
    lambda_: float = 2.0

    def __post_init__(self) -> None:
        _positive("step_size", self.step_size)
        gb = self.goal_bias
        if isinstance(gb, bool) or not isinstance(gb, (int, float)) or not 0 <= gb <= 1:
            raise InvalidConfigError(f"goal_bias must be in [0, 1]; got {gb!r}")
        _count("max_iterations", self.max_iterations)
        if self.max_samples is not None:
            _count("max_samples", self.max_samples)
        if self.weights is not None:
            for i, w in enumerate(self.weights):
                if isinstance(w, bool) or not isinstance(w, (int, float)) or not (
                    math.isfinite(w) and w > 0
                ):
                    raise InvalidConfigError(f"weights[{i}] must be a finite number > 0; got {w!r}")
        _count("seed", self.seed, minimum=0)
        if self.seed >= 2**63:
            raise InvalidConfigError(f"seed must be an integer in [0, 2**63); got {self.seed!r}")
        if self.max_time_s is not None:
            _positive("max_time_s", self.max_time_s)
        if self.delta is not None:
            _positive("delta", self.delta)
        lam = self.lambda_
        if isinstance(lam, bool) or not isinstance(lam, (int, float)) or not (
            math.isfinite(lam) and lam > 1
        ):
            raise InvalidConfigError(f"lambda_ must be a finite number > 1; got {lam!r}")

    @property
    def geodesic_step(self) -> float:
        """The projected planners' delta [configuration units]."""
        return self.delta if self.delta is not None else min(0.05, self.step_size / 2)

    @property
    def ompl_seed(self) -> int:
        """The seed handed to OMPL's generator: a 32-bit seed > 0 (OMPL ignores 0)."""
        return self.seed % (2**32 - 1) + 1
