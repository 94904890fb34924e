"""The arm's entry in the robot registry (:class:`robots.registry.RobotDriver`): a fixed-base
7-DoF arm whose task frame is the tool site, judged by MuJoCo collision detection along each
edge, executed through its position servos, its tasks measured against their known
constraint.

Importing this module loads neither NumPy nor MuJoCo."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..exceptions import RobotError
from .joints import JOINTS

_DATA = Path(__file__).resolve().parents[1] / "data" / "arm"


@dataclass(frozen=True)
class ArmDriver:
    """The arm's driver. Attributes as in :class:`robots.registry.RobotDriver`;
    ``execution_note``: how its paths are executed, for reports."""

    name: str = "arm"
    description: str = "a Panda-like 7-DoF arm on a table with a box obstacle (MuJoCo)"
    planning_joints: tuple[str, ...] = JOINTS
    fixed_base: bool = True
    task_frame: str = "the tool site's position in the world frame [m]"
    tasks: tuple[str, ...] = ("carry", "wipe")
    demonstrations_dir: Path = field(default=_DATA)
    execution_note: str = (
        "The arm's (`robots.arm.execution.execute`): each segment timed from the joints' speed "
        "limits, the servo targets interpolated at every physics step, contacts and speed "
        "limits judged throughout, then a final hold; the end error is the tool site against "
        "where the goal configuration puts it."
    )

    camera: tuple = ((0.2, 0.0, 0.25), 2.1, 90.0, -22.0)
    """How a picture of it is framed (the viewer's initial camera, ``mrrt execute --gif``):
    (look-at point (3,) [m], distance [m], azimuth [deg], elevation [deg]) as MuJoCo's free
    camera takes them: the table and the obstacle seen from the front (-y)."""
    viewer_chart: tuple = ((-0.7, 0.0, 0.45), 0.5)
    """Where the viewer draws the manifold's chart: (centre (3,) [m], the demonstrations'
    largest extent [m]), left of the table in the x-z plane facing the camera."""

    def load(self):
        from .robot import load

        return load()

    def lsml(self, task: str):
        from .experiment import LSML

        return LSML

    def evaluator(self, robot, task: str, rollout: Mapping | None):
        """The task's :class:`~robots.arm.ArmEvaluator` (its allowed contacts, the default
        resolution; a task of a user's file: no allowed contact). ``rollout`` (a
        floating-base rollout's settings) does not apply to the arm's kinematic evaluator and
        is not used."""
        from .demonstrations import evaluator_for
        from .evaluation import ArmEvaluator
        from .tasks import TASKS

        return evaluator_for(robot, TASKS[task]) if task in TASKS else ArmEvaluator(robot)

    def task_point(self, robot, q, stance: str | None):
        return robot.tool_pose(robot.check(q))[0]

    def solve_target(self, robot, task: str, target, near):
        """Tool IK at the task's tool orientation, from the configuration in ``near`` whose
        tool is nearest the target (the redundancy resolved toward the home pose)."""
        import numpy as np

        from .ik import ToolIK
        from .tasks import tool_rotation

        tgt = np.asarray(target, dtype=float)
        if tgt.shape != (3,) or not np.isfinite(tgt).all():
            raise RobotError(f"target must be a finite (3,) position [m]; got {target!r}")
        near = np.asarray(near, dtype=float).reshape(-1, robot.dim)
        pos = robot.tool_pose(near)[0]
        q0 = near[int(np.argmin(np.linalg.norm(pos - tgt, axis=1)))]
        return ToolIK(robot).solve(tgt, tool_rotation(robot), q0)

    def execute(self, robot, evaluator, path, execution, *, task, stance, end_support,
                target) -> dict:  # fmt: skip
        """:func:`robots.arm.execution.execute`; also ``tracking_error_rad`` and
        ``exec_violation`` (the constraint along the executed configurations; None for a task
        without a known constraint)."""
        from .execution import execute
        from .tasks import TASKS

        return self._record(execute(robot, path, execution, evaluator, TASKS.get(task), target))

    @staticmethod
    def _record(res) -> dict:
        return {
            "executable": bool(res.valid),
            "exec_reason": res.reason,
            "exec_failed_segment": res.failed_segment,
            "task_error_mm": None if res.task_error is None else 1e3 * res.task_error,
            "end_support": None,
            "tracking_error_rad": res.tracking_error,
            "exec_violation": res.violation,
        }

    def timed_trajectory(self, robot, path, execution):
        """The servo targets :meth:`execute` commands for a path, at every physics step
        (:func:`robots.arm.execution.timed_trajectory`), for ``mrrt execute --export``."""
        from ..sim import ExecutionConfig
        from .execution import timed_trajectory

        return timed_trajectory(robot, path, execution or ExecutionConfig())

    def execute_trajectory(self, robot, evaluator, trajectory, *, task, target) -> dict:
        """Timed servo targets (an exported trajectory) run and judged as :meth:`execute`
        runs a path (:func:`robots.arm.execution.execute_trajectory`); the same record."""
        from .execution import execute_trajectory
        from .tasks import TASKS

        res = execute_trajectory(robot, trajectory, evaluator, TASKS.get(task), target)
        return self._record(res)

    def execute_motion(self, robot, evaluator, path, execution, *, task, target):
        """:meth:`execute`, and the executed motion for a viewer or a renderer.

        Returns:
            (record, motion): the record as :meth:`execute`'s; motion {"time": (S + 1,) [s],
            "qpos": (S + 1, nq) the model's positions (row 0: the start at rest),
            "q": (S + 1, dim) the planned joints' angles in them [rad], "vertex_times": (T,)
            when each vertex is commanded [s], "dt": the physics step [s]}.
        """
        import numpy as np

        from ..sim import ExecutionConfig
        from .execution import execute, segment_times
        from .tasks import TASKS

        p = np.asarray(path, dtype=float)
        cfg = execution or ExecutionConfig()
        res = execute(robot, p, cfg, evaluator, TASKS.get(task), target)
        m = robot.model
        qpos = np.tile(m.qpos0, (len(res.qpos) + 1, 1))
        qpos[0, robot.qpos_index] = p[0]
        qpos[1:, robot.qpos_index] = res.qpos
        dt = float(m.opt.timestep)
        times = segment_times(robot, p, cfg) if len(p) > 1 else np.zeros(0)
        steps = np.maximum(1, np.ceil(times / dt))  # as execute steps each segment
        motion = {
            "time": np.arange(len(qpos)) * dt,
            "qpos": qpos,
            "q": qpos[:, robot.qpos_index],
            "vertex_times": np.concatenate([[0.0], np.cumsum(steps)]) * dt,
            "dt": dt,
        }
        return self._record(res), motion

    def measure(self, robot, task: str, path) -> dict | None:
        """The task's true constraint along a path's straight edges at the evaluator's
        resolution ({quantity: {"max", "mean"}})."""
        import numpy as np

        from .evaluation import ArmEvaluatorConfig
        from .tasks import TASKS, violation

        if task not in TASKS:
            return None
        res = ArmEvaluatorConfig.resolution
        return violation(robot, TASKS[task], np.asarray(path), res).summary()

    def analytic_constraint(self, robot, task: str):
        """The shipped task's true constraint as an :class:`~planners.ompl.AnalyticConstraint`
        (:func:`robots.arm.constraints.constraint_for`: carry's tool axis vertical, wipe's
        tool flat on the plane), for planners that plan on it; None for a task of a user's
        file (its constraint is not known)."""
        from .constraints import constraint_for
        from .tasks import TASKS

        return constraint_for(robot, TASKS[task]) if task in TASKS else None

    def demonstrations_measure(self, robot, task: str, trajectories) -> dict | None:
        """The same measure over every demonstration sample (as recorded: measured through
        the servos)."""
        import numpy as np

        from .tasks import TASKS, violation

        if task not in TASKS:
            return None
        allq = np.concatenate([np.asarray(t, dtype=float) for t in trajectories])
        return violation(robot, TASKS[task], allq, np.inf).summary()

    def generate_demonstrations(self, out, seed, only, families, check) -> int:
        """Record the tasks' demonstrations again (:func:`robots.arm.demonstrations.record`:
        tool IK along each stroke, played through the servos, every transition judged) into
        ``out/<task>.json``; ``check``: compare with the files (to 1e-9 rad), write nothing.
        ``seed`` does not apply (the recording is deterministic). Returns the number of tasks
        whose recording failed or differs.

        Raises:
            RobotError: ``families`` (the arm has none) or an unknown task in ``only``.
        """
        import numpy as np

        from .demonstrations import load_demonstrations, record, save_demonstrations

        if families:
            raise RobotError("the arm has no demonstration families")
        unknown = sorted(set(only or ()) - set(self.tasks))
        if unknown:
            raise RobotError(f"the arm has no tasks {unknown}; its tasks: {list(self.tasks)}")
        arm, failed = self.load(), 0
        for name in only or self.tasks:
            try:
                d = record(arm, name)
            except RobotError as e:
                print(f"{name}: recording failed: {e}")
                failed += 1
                continue
            path = Path(out) / f"{name}.json"
            if check:
                same = path.is_file() and all(
                    a.shape == b.shape and np.abs(a - b).max() <= 1e-9
                    for a, b in zip(d.trajectories, load_demonstrations(path).trajectories,
                                    strict=False)  # fmt: skip
                )
                print(f"{name}: {'agrees with' if same else 'DIFFERS from'} {path}")
                failed += not same
            else:
                print(f"{name}: {[len(t) for t in d.trajectories]} samples -> "
                      f"{save_demonstrations(d, path)}")  # fmt: skip
        return failed

    def report_notes(self, cfg) -> list[str]:
        """What the arm's rows measure (the paper has no arm)."""
        from .evaluation import ArmEvaluatorConfig

        res = ArmEvaluatorConfig.resolution
        return [
            "The arm (robots/arm) is not in the paper: each edge is checked for collisions with "
            f"the table, the obstacle and itself by MuJoCo at most {res} rad apart per joint, "
            "and for the joint limits.",
            "The arm's tasks have a known constraint that no planner sees: the violation rows "
            f"measure it along each found path's straight edges ({res} rad apart), the "
            "demonstrations' own over their recorded samples (measured through the servos), "
            "and along the executed motions (the servos' measured joints).",
        ]


DRIVER = ArmDriver()
"""The registry's entry (``robots/data/robots.toml``)."""

__all__ = ["ArmDriver", "DRIVER"]
