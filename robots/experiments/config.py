"""Settings of the Table 1 experiment: the same for every task (seed section 5.1)."""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from torchmanifold import LSMLConfig

from ..exceptions import RobotError
from ..sim import ExecutionConfig, RolloutConfig
from .planner_choice import DEFAULT_PLANNERS, check_planners
from .trial import PlannerSettings

PAPER_TABLE1 = {  # seed Table 1: averages over 10 trials
    "path_length": {"step": (40.9, 38.0), "kick": (52.5, 49.4), "backstep": (47.2, 37.5)},
    "n_samples": {"step": (268.63, 199.2), "kick": (291.0, 249.3), "backstep": (293.4, 189.8)},
    "tree_size": {"step": (127.7, 127.0), "kick": (140.3, 137.7), "backstep": (120.7, 108.4)},
    "n_invalid": {"step": (140.6, 74.4), "kick": (150.7, 111.6), "backstep": (172.7, 81.4)},
    "smoothness": {
        "step": (0.0051, 0.0049),
        "kick": (0.0055, 0.0041),
        "backstep": (0.0046, 0.0043),
    },
}
METRIC_LABELS = {
    "path_length": "Average path length",
    "n_samples": "Average number of samples",
    "tree_size": "Average tree size",
    "n_invalid": "Average number of invalid samples",
    "smoothness": "Smoothness {nRMSE}",
}


@dataclass(frozen=True)
class ExperimentConfig:
    """One reproduction run of Table 1.

    Attributes:
        tasks: tasks to plan: shipped names (any registered robot's: "step", "kick",
            "backstep", "walk", "carry", "wipe") or demonstration file paths; checked at
            construction (each must load; no duplicate value or task name; at least one).
            Each task is planned on the robot its demonstrations name.
        trials: seeded trials per task and planner (10 in the paper).
        seed: trial i of both planners uses planner seed ``seed + i`` (an integer >= 0).
        max_iterations: iteration budget of every planning run.
        goal_bias: probability of sampling the goal (0.1 in the paper).
        tolerance_steps: goal tolerance in step lengths (1: the goal is one step away).
        bound_margin: sampling box = the demonstrations' bounding box widened on each side by
            this fraction of its extent (at least ``bound_floor``), clipped to the joint limits.
        bound_floor: least widening per side [rad].
        crrt_norm: norm of cRRT's metric; 2 makes a cRRT step of dx as long as mRRT's
            geodesic step of dx (the paper's L1 metric is norm=1).
        manifold_tolerance: mRRT's start and goal must lie within this distance of the learned
            manifold (``ManifoldRRTConfig.manifold_tolerance``) [rad].
        planners: planners to run, names in the registry
            ``robots.experiments.planner_registry`` (the report has one column per planner in
            this order; the paper's values only for cRRT and mRRT).
        baseline: the planner every other is compared with (the report's ratios); one of
            ``planners``; None: the first planner.
        workers: parallel worker processes running trials (the default runner's).
        render: render one mRRT execution per task as a filmstrip and a GIF.
        out: results folder (written as one set, see :class:`robots.runner.ResultSet`).
        cache_dir: model cache folder; None = ``<out's parent>/models`` (outside the swapped
            results folder, shared by the experiments writing beside it).
        lsml: training settings of every task's manifold; None: each task's robot's default
            (:meth:`robots.registry.RobotDriver.lsml`).
        rollout: the floating-base rollout evaluator's settings (a robot whose evaluator
            takes other settings, such as a fixed-base robot's kinematic one, does not use them).
        execution: how every successful path is executed as one continuous motion (the table's
            "executes" and "physical end error" rows); None skips the execution.
    """

    tasks: tuple[str, ...] = ("step", "kick", "backstep")
    trials: int = 10
    seed: int = 0
    max_iterations: int = PlannerSettings.max_iterations  # the planner settings' defaults
    goal_bias: float = PlannerSettings.goal_bias
    tolerance_steps: float = PlannerSettings.tolerance_steps
    bound_margin: float = 0.5
    bound_floor: float = 0.1
    crrt_norm: int = PlannerSettings.crrt_norm
    manifold_tolerance: float = PlannerSettings.manifold_tolerance
    planners: tuple[str, ...] = DEFAULT_PLANNERS
    baseline: str | None = None
    workers: int = 2
    render: bool = True
    out: Path = Path("results/table1")
    cache_dir: Path | None = None
    lsml: LSMLConfig | None = None
    rollout: RolloutConfig = field(default_factory=lambda: RolloutConfig(nthread=1))
    execution: ExecutionConfig | None = field(default_factory=ExecutionConfig)

    def __post_init__(self) -> None:
        from ..demonstrations import as_task
        from ..registry import registry

        shipped = registry().shipped_tasks()

        if isinstance(self.tasks, str | os.PathLike):
            raise RobotError(f"tasks must be a sequence of names or paths; got {self.tasks!r}")
        tasks = tuple(os.fspath(t) for t in self.tasks)
        if not tasks:
            raise RobotError("tasks must name at least one task (a shipped name or a file)")
        names: dict[str, str] = {}
        robots: dict[str, str | None] = {}  # task name -> its robot
        for t in tasks:
            if tasks.count(t) > 1:
                raise RobotError(f"task {t!r} is given twice")
            if t not in shipped and "/" not in t and os.sep not in t and not os.path.exists(t):
                raise RobotError(
                    f"unknown task {t!r}: neither a shipped task ({', '.join(sorted(shipped))}) "
                    "nor a demonstration file"
                )
            try:
                task = as_task(t)
            except RobotError as e:
                raise RobotError(f"task {t!r}: {e}") from None
            if task.name in names:
                raise RobotError(
                    f"tasks {names[task.name]!r} and {t!r} are both named {task.name!r}"
                )
            names[task.name] = t
            robots[task.name] = task.robot
        object.__setattr__(self, "tasks", tasks)
        planners, baseline = check_planners(self.planners, self.baseline)
        from .planner_registry import check_task

        for p in planners:  # e.g. an analytic-constraint planner on a robot without one
            for name, robot in robots.items():
                check_task(p, robot, name)
        object.__setattr__(self, "planners", planners)
        object.__setattr__(self, "baseline", baseline)
        object.__setattr__(self, "out", Path(self.out))
        if self.cache_dir is not None:
            object.__setattr__(self, "cache_dir", Path(self.cache_dir))
        for name in ("trials", "max_iterations", "workers"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise RobotError(f"{name} must be an integer >= 1; got {v!r}")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**63 - self.trials:
            raise RobotError(f"seed must be an integer in [0, 2**63 - trials); got {s!r}")
        for name in ("bound_margin", "bound_floor"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise RobotError(f"{name} must be a finite number > 0; got {v!r}")
            if not v > 0:
                raise RobotError(f"{name} must be > 0; got {v!r}")
        self.settings  # noqa: B018  (goal_bias, tolerance_steps, ...: checked there)
        from ..runner import check_job_count

        check_job_count(
            len(tasks) * len(self.planners) * self.trials,
            f"{len(tasks)} tasks x {len(self.planners)} planners x {self.trials} trials",
        )
        if self.lsml is not None and not isinstance(self.lsml, LSMLConfig):
            raise RobotError(
                f"lsml must be an LSMLConfig or None; got {type(self.lsml).__name__}"
            )
        if not isinstance(self.rollout, RolloutConfig):
            raise RobotError(f"rollout must be a RolloutConfig; got {type(self.rollout).__name__}")
        if self.execution is not None and not isinstance(self.execution, ExecutionConfig):
            raise RobotError(
                f"execution must be an ExecutionConfig or None; got {type(self.execution).__name__}"
            )

    @property
    def settings(self) -> PlannerSettings:
        """The planner settings of every trial (:class:`PlannerSettings`)."""
        return PlannerSettings(
            goal_bias=self.goal_bias,
            max_iterations=self.max_iterations,
            tolerance_steps=self.tolerance_steps,
            crrt_norm=self.crrt_norm,
            manifold_tolerance=self.manifold_tolerance,
        )

    @property
    def models_dir(self) -> Path:
        """The model cache folder."""
        return self.cache_dir if self.cache_dir is not None else self.out.parent / "models"

    def to_json(self) -> dict[str, Any]:
        """The config as JSON values (paths as strings)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Path):
                v = str(v)
            elif f.name in ("lsml", "rollout", "execution") and v is not None:
                v = asdict(v)
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        return out
