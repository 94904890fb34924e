"""The viewer's settings and the outcome of a target release."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from torchmanifold import LSMLConfig

from ..exceptions import ViewerError
from ..experiments.trial import PlannerSettings
from ..sim import ExecutionConfig
from ..task_goals import TaskGoalConfig

PLANNER_NAMES = (
    "mRRT", "cRRT", "mRRT-Connect", "cRRT-Connect",
    "OMPL-RRT", "OMPL-RRTConnect", "OMPL-KPIECE1", "OMPL-BiTRRT",
    "OMPL-Projected-RRT", "OMPL-Projected-RRTConnect",
)  # fmt: skip
"""The planners a target release can use (names in ``robots.experiments.PLANNERS``)."""


def _number(name: str, v, lo: float, hi: float) -> None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ViewerError(f"{name} must be a finite number; got {v!r}")
    if not lo <= v <= hi:
        raise ViewerError(f"{name} must be in [{lo:g}, {hi:g}]; got {v!r}")


@dataclass(frozen=True)
class ViewerConfig:
    """Settings of :class:`robots.viewer.Viewer`.

    Attributes:
        host: the address the page is served on ("127.0.0.1": this machine only).
        port: the port, in [0, 65535]; 0 takes any free one (8080 is viser's default).
        planner: the planner of a target release, one of :data:`PLANNER_NAMES`.
        seed: the planner's seed, in [0, 2**63).
        settings: planner settings (default Table 1's).
        execution: how a path is timed for execution (default ``ExecutionConfig()``).
        goal: the task-space goal solver's settings; None: as the goals experiment solves
            them (``projection_start="auto"``, no farther from the manifold than 0.9 times
            mRRT's ``manifold_tolerance``).
        cache_dir: the model cache (``mrrt plan --demos``'s, "results/models").
        lsml: training settings of a manifold that is not in the cache; None: ``LSMLConfig()``.
        speed: playback speed, a multiple of real time, in [0.05, 10].
        fps: playback frames per second, in [1, 120].
        chart_size: the demonstrations' largest extent in the chart drawing [m], in (0, 10];
            None: the robot's (its driver's ``viewer_chart``; else 0.3 m).
    """

    host: str = "127.0.0.1"
    port: int = 8080
    planner: str = "mRRT"
    seed: int = 0
    settings: PlannerSettings = field(default_factory=PlannerSettings)
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)
    goal: TaskGoalConfig | None = None
    cache_dir: str | os.PathLike = "results/models"
    lsml: LSMLConfig | None = None
    speed: float = 1.0
    fps: float = 30.0
    chart_size: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.host, str) or not self.host:
            raise ViewerError(f"host must be a non-empty address; got {self.host!r}")
        p = self.port
        if isinstance(p, bool) or not isinstance(p, int) or not 0 <= p <= 65535:
            raise ViewerError(f"port must be an integer in [0, 65535]; got {p!r}")
        if self.planner not in PLANNER_NAMES:
            raise ViewerError(f"planner must be one of {PLANNER_NAMES}; got {self.planner!r}")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**63:
            raise ViewerError(f"seed must be an integer in [0, 2**63); got {s!r}")
        _number("speed", self.speed, 0.05, 10)
        _number("fps", self.fps, 1, 120)
        if self.chart_size is not None:
            _number("chart_size", self.chart_size, 1e-6, 10)
        for name, kind in (("settings", PlannerSettings), ("execution", ExecutionConfig),
                           ("goal", TaskGoalConfig), ("lsml", LSMLConfig)):  # fmt: skip
            v = getattr(self, name)
            if not isinstance(v, kind) and not (v is None and name in ("goal", "lsml")):
                raise ViewerError(f"{name} must be a {kind.__name__}; got {v!r}")
        if not isinstance(self.cache_dir, str | os.PathLike):
            raise ViewerError(f"cache_dir must be a folder path; got {self.cache_dir!r}")

    def goal_config(self) -> TaskGoalConfig:
        """The goal solver's settings (see ``goal``)."""
        if self.goal is not None:
            return self.goal
        tol = 0.9 * self.settings.manifold_tolerance
        return TaskGoalConfig(projection_start="auto", max_off_manifold=tol)


@dataclass
class ReleaseOutcome:
    """What releasing the target did.

    Attributes:
        target: (3,) the target of the robot's task frame [m]: a floating base's swing sole
            in the stance frame, a fixed-base robot's task frame in the world frame.
        status: "executed" (a path was found and the motion passes every check),
            "not executable" (found, but the motion fails), "no path", "unreachable" or
            "unstable" (the goal solver's), or "error".
        message: one line for the page.
        goal: the goal solver's result (``robots.TaskGoalResult``; a fixed-base robot: the
            (dim,) goal configuration its driver's ``solve_target`` gave), or None.
        record: the planning trial's record (``robots.experiments.run_trial``), or None.
        execution: the executed motion (``robots.ExecutionResult``; a fixed-base robot: its
            driver's execution record), or None.
        solve_s, plan_s, execute_s: time in the goal solver, the planner and the execution [s].
        time_to_motion_s: from the release to the new motion's first frame sent to the page
            (with the tree, the verdict and the chart) [s].
    """

    target: np.ndarray
    status: str
    message: str
    goal: object | None = None
    record: dict | None = None
    execution: object | None = None
    solve_s: float = 0.0
    plan_s: float = 0.0
    execute_s: float = 0.0
    time_to_motion_s: float = math.nan

    @property
    def planned(self) -> bool:
        """A path to the goal came back."""
        return bool(self.record and self.record.get("success"))
