"""The KHR-2HV's entry in the robot registry (:class:`robots.registry.RobotDriver`): a
floating-base humanoid whose task frame is the swing sole relative to the stance sole, judged
by the MuJoCo rollout evaluator and executed through its servos with load compensation.

Importing this module loads neither NumPy nor MuJoCo."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..exceptions import RobotError
from .joints import PLANNING_JOINTS

_DATA = Path(__file__).resolve().parents[1] / "data" / "demonstrations"


@dataclass(frozen=True)
class KHR2HVDriver:
    """The humanoid's driver. Attributes as in :class:`robots.registry.RobotDriver`;
    ``execution_note``: how its paths are executed, for reports."""

    name: str = "khr2hv"
    description: str = "the KHR-2HV humanoid (MuJoCo), 10 leg joints planned"
    planning_joints: tuple[str, ...] = PLANNING_JOINTS
    fixed_base: bool = False
    task_frame: str = "the swing sole's centre relative to the stance sole [m]"
    tasks: tuple[str, ...] = ("step", "kick", "backstep")
    demonstrations_dir: Path = field(default=_DATA)
    execution_note: str = (
        "The humanoid's (`robots.sim.execute`, `ExecutionConfig` defaults): each segment timed "
        "from the servo speed limit, no re-placement between segments, judged over the whole "
        "motion by the evaluator's thresholds, then a final hold; the end error is the physical "
        "swing-sole position against where the goal configuration puts it, in the stance frame."
    )

    def load(self):
        from .robot import load

        robot = load()
        if robot.planning_joints != self.planning_joints:
            raise RobotError("the KHR-2HV driver's planning joints differ from the model's")
        return robot

    def lsml(self, task: str):
        from torchmanifold import LSMLConfig

        return LSMLConfig()

    def evaluator(self, robot, task: str, rollout: Mapping | None):
        from ..sim import RolloutConfig, RolloutEvaluator
        from ..sim.support import SupportThresholds

        d = dict(rollout or {})
        d.setdefault("nthread", 1)
        if isinstance(d.get("support"), Mapping):
            d["support"] = SupportThresholds(**d["support"])
        try:
            cfg = RolloutConfig(**d)
        except TypeError as e:
            raise RobotError(f"bad rollout settings {sorted(d)}: {e}") from None
        return RolloutEvaluator(robot, cfg)

    def stateful_evaluator(self, robot, task: str, thresholds=None):
        """The task's evaluator of the stateful planners (cRRT-state, mRRT-state): a
        :class:`robots.sim.StatefulRollout` with the KHR-2HV's segment time
        (:mod:`robots.khr2hv.stateful`); ``thresholds``: the quasi-static evaluator's
        :class:`~robots.sim.RolloutConfig` (default: the quasi-static trials')."""
        from .stateful import stateful_evaluator

        return stateful_evaluator(robot, thresholds=thresholds)

    def task_point(self, robot, q, stance: str | None):
        from ..sim import swing_position

        return swing_position(robot, q, stance or "r")

    def solve_target(self, robot, task: str, target, near):
        raise RobotError(
            "the humanoid's task-space goals lie on the learned manifold: use "
            "robots.task_goals.solve_task_goal (mrrt plan --target does)"
        )

    def execute(self, robot, evaluator, path, execution, *, task, stance, end_support,
                target) -> dict:  # fmt: skip
        from ..sim import execute

        res = execute(robot, path, execution, evaluator, target=target,
                      stance=stance or "r", end_support=end_support)  # fmt: skip
        return {
            "executable": bool(res.valid),
            "exec_reason": res.reason,
            "exec_failed_segment": res.failed_segment,
            "task_error_mm": None if res.task_error is None else 1e3 * res.task_error,
            "end_support": str(res.end_support),
        }

    def measure(self, robot, task: str, path) -> dict | None:
        return None  # the humanoid's tasks have no known constraint

    def demonstrations_measure(self, robot, task: str, trajectories) -> dict | None:
        return None

    def analytic_constraint(self, robot, task: str):
        return None  # no task of the humanoid has an analytic constraint

    def generate_demonstrations(self, out, seed, only, families, check) -> int:
        """Regenerate the shipped keyframed demonstrations (or the families) into ``out``
        (:func:`robots.demonstrations.__main__.regenerate`); ``check``: compare, write nothing.
        Returns the number of files that failed or differ.

        Raises:
            ValueError: ``only`` names a task without keyframes.
        """
        from ..demonstrations.__main__ import check_targets, regenerate

        if not check:
            check_targets(out, only, families)
        return regenerate(out, seed, only, families, check, progress=True)

    def report_notes(self, cfg) -> list[str]:
        """How the humanoid's runs differ from the paper (``cfg``: an ExperimentConfig)."""
        return [
            "Simulator: MuJoCo with our own KHR-2HV model (primitive boxes, published masses), "
            "not Webots.",
            "Each expansion places the robot statically at q_near, commands q_new through the P "
            f"servos for {cfg.rollout.motion_time} s and holds {cfg.rollout.settle_time} s; the "
            "thresholds are in `RolloutConfig`.",
            "The demonstrations are our own keyframed motions (robots/demonstrations), not the "
            "paper's.",
        ]


DRIVER = KHR2HVDriver()
"""The registry's entry (``robots/data/robots.toml``)."""

__all__ = ["KHR2HVDriver", "DRIVER"]
