"""The planner settings of every experiment's trials: one schema for the dataclass, the sweep's
settings and the command line's defaults.

:class:`PlannerSettings` is the source: each field's default is Table 1's, and its metadata say
whether a sweep may vary it (``"sweep"``: how a grid value is checked: ``"positive"``,
``"probability"``, ``"positive_int"`` or a tuple of choices) and what it is (``"help"``, with
its unit). :data:`robots.experiments.sweep.SETTINGS` and the ``--max-iterations`` help of the
experiments are built from them. This module loads neither torch nor MuJoCo (the command line's
parser imports it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from ..exceptions import RobotError

SAMPLINGS = ("box", "manifold")
"""mRRT's random points: the sampling box (seed Algorithm 2) or the learned manifold."""
COMPUTE_PATHS = ("auto", "torch", "compiled")
"""mRRT's manifold computation (``ManifoldRRTConfig.backend``): compiled where available, the
torch reference, or the compiled (Numba) path."""
BACKENDS = COMPUTE_PATHS
"""Deprecated name of :data:`COMPUTE_PATHS`."""
MANIFOLD_TOLERANCE = 0.05
"""mRRT's default start/goal distance to the learned manifold [rad]
(``robots.task_goals.MRRT_MANIFOLD_TOLERANCE``, a test keeps them equal)."""


def _finite_positive(name: str, v: Any) -> None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
        raise RobotError(f"{name} must be a finite number > 0; got {v!r}")


def _setting(default: Any, help: str, sweep: str | tuple | None) -> Any:
    return field(default=default, metadata={"help": help, "sweep": sweep})


@dataclass(frozen=True)
class PlannerSettings:
    """What a sweep varies; the defaults are Table 1's (the same for every task).

    Attributes:
        goal_bias: probability of sampling the goal (0.1 in the paper), in [0, 1].
        step_scale: the expansion step is ``dx = step_scale * setup.step_size``, the task's
            neighbour step size (:func:`planners.neighbour_step_size`) scaled.
        max_iterations: iteration budget of every planning run.
        tolerance_steps: goal tolerance in steps: ``tolerance = tolerance_steps * dx`` (1: the
            goal is one step away) [configuration units].
        crrt_norm: norm of cRRT's metric, 1 or 2; 2 makes a cRRT step of dx as long as mRRT's
            geodesic step of dx (the paper's L1 metric is norm=1).
        manifold_tolerance: mRRT's start and goal must lie within this distance of the learned
            manifold [rad].
        backend: mRRT's compute path (:data:`COMPUTE_PATHS`): "auto" (compiled where
            available), "torch", "compiled". Named as ``ManifoldRRTConfig.backend`` and as
            in the records this project has written; it is not the runner (``--runner``).
        sampling: mRRT's random points: "box" (seed Algorithm 2) or "manifold" (opt-in).
        max_time_s: wall-time budget of one planning run [s], or None (no budget); not a
            sweep setting (it would make records depend on the machine).
    """

    goal_bias: float = _setting(0.1, "probability of sampling the goal", "probability")
    step_scale: float = _setting(1.0, "step = step_scale x the task's dx", "positive")
    max_iterations: int = _setting(3000, "iteration budget per run", "positive_int")
    tolerance_steps: float = _setting(1.0, "goal tolerance in steps", "positive")
    crrt_norm: int = _setting(2, "cRRT's metric: 1 (paper) or 2", (1, 2))
    manifold_tolerance: float = _setting(
        MANIFOLD_TOLERANCE, "mRRT's start/goal tolerance [rad]", "positive"
    )
    backend: str = _setting("auto", "mRRT's compute path (not the runner)", COMPUTE_PATHS)
    sampling: str = _setting("box", "mRRT's random samples", SAMPLINGS)
    max_time_s: float | None = _setting(None, "wall-time budget per run [s]", None)

    def __post_init__(self) -> None:
        gb = self.goal_bias
        if isinstance(gb, bool) or not isinstance(gb, int | float) or not 0 <= gb <= 1:
            raise RobotError(f"goal_bias must be a number in [0, 1]; got {gb!r}")
        for name in ("step_scale", "tolerance_steps", "manifold_tolerance"):
            _finite_positive(name, getattr(self, name))
        mi = self.max_iterations
        if isinstance(mi, bool) or not isinstance(mi, int) or mi < 1:
            raise RobotError(f"max_iterations must be an integer >= 1; got {mi!r}")
        if self.crrt_norm not in (1, 2) or isinstance(self.crrt_norm, bool):
            raise RobotError(f"crrt_norm must be 1 or 2; got {self.crrt_norm!r}")
        if self.backend not in COMPUTE_PATHS:
            raise RobotError(f"backend must be one of {COMPUTE_PATHS}; got {self.backend!r}")
        if self.sampling not in SAMPLINGS:
            raise RobotError(f"sampling must be one of {SAMPLINGS}; got {self.sampling!r}")
        if self.max_time_s is not None:
            _finite_positive("max_time_s", self.max_time_s)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any] | None) -> PlannerSettings:
        """Settings from a dict; missing keys take the defaults, unknown keys are an error."""
        if data is not None and not isinstance(data, Mapping):
            raise RobotError(f"planner settings are a table of their fields; got {data!r}")
        data = dict(data or {})
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise RobotError(f"unknown planner settings {unknown}; known: {sorted(known)}")
        return cls(**data)

    @classmethod
    def sweepable(cls) -> dict[str, tuple[str | tuple, str]]:
        """The fields a sweep may vary: ``{name: (check, help)}`` in field order."""
        return {f.name: (f.metadata["sweep"], f.metadata["help"]) for f in fields(cls)
                if f.metadata.get("sweep") is not None}  # fmt: skip


__all__ = ["PlannerSettings", "SAMPLINGS", "COMPUTE_PATHS", "MANIFOLD_TOLERANCE"]
