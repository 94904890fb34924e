"""Settings of the Table 1 experiment: the same for every task (seed section 5.1)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from torchmanifold import LSMLConfig

from ..exceptions import RobotError
from ..sim import RolloutConfig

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
        tasks: tasks to plan, among "step", "kick", "backstep".
        trials: seeded trials per task and planner (10 in the paper).
        seed: trial i of both planners uses planner seed ``seed + i``.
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
        planners: planners to run, names in the registry ``robots.experiments.backends``
            (the report compares "cRRT" with "mRRT").
        workers: parallel processes running trials.
        render: render one mRRT path per task as a filmstrip and a GIF.
        out: results folder.
        lsml: training settings of every task's manifold.
        rollout: the evaluator's settings.
    """

    tasks: tuple[str, ...] = ("step", "kick", "backstep")
    trials: int = 10
    seed: int = 0
    max_iterations: int = 3000
    goal_bias: float = 0.1
    tolerance_steps: float = 1.0
    bound_margin: float = 0.5
    bound_floor: float = 0.1
    crrt_norm: int = 2
    manifold_tolerance: float = 0.05
    planners: tuple[str, ...] = ("cRRT", "mRRT")
    workers: int = 2
    render: bool = True
    out: Path = Path("results/table1")
    lsml: LSMLConfig = field(default_factory=LSMLConfig)
    rollout: RolloutConfig = field(default_factory=lambda: RolloutConfig(nthread=1))

    def __post_init__(self) -> None:
        from ..demonstrations.tasks import TASKS

        for t in self.tasks:
            if t not in TASKS:
                raise RobotError(f"unknown task {t!r}; choose among {sorted(TASKS)}")
        for name in ("trials", "max_iterations", "workers"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise RobotError(f"{name} must be an integer >= 1; got {v!r}")
        if not 0 <= self.goal_bias <= 1:
            raise RobotError(f"goal_bias must be in [0, 1]; got {self.goal_bias!r}")
        from .backends import get

        if not self.planners:
            raise RobotError("planners must name at least one planner")
        for p in self.planners:
            get(p)  # an unknown name is an error here, before any work
        for name in ("tolerance_steps", "bound_margin", "bound_floor", "manifold_tolerance"):
            if not getattr(self, name) > 0:
                raise RobotError(f"{name} must be > 0; got {getattr(self, name)!r}")
