"""Record the arm's demonstrations: tool IK along each stroke, played through the position
servos in MuJoCo, every transition judged by the task's evaluator, saved in the demonstration
file format (version 2) with the arm's joint names."""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..demonstrations.data import Demonstrations, read, save
from ..exceptions import RobotError
from .evaluation import ArmEvaluator, ArmEvaluatorConfig
from .ik import ToolIK
from .robot import JOINTS, Arm
from .tasks import ArmTask, Stroke, task, tool_rotation, violation

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "arm"
"""The shipped arm demonstrations: ``<task>.json``."""

DEMO_LIMITS = {"tilt_deg": 2.0, "height_mm": 3.0, "orientation_deg": 2.0}
"""The most a recorded demonstration may violate its task's constraint (the issue's 2 degrees
of tilt; a pad pressed 1 mm into the soft contact stays within 3 mm of the plane)."""


@dataclass(frozen=True)
class RecordConfig:
    """How strokes are played.

    Attributes:
        speed: mean tool speed along a stroke [m/s]; the arc length follows a minimum-jerk
            profile from rest to rest (peak speed 1.875 x the mean).
        dt: sampling period of the recorded joints [s]; a whole number of physics steps. At
            the default speed a sample every 1 cm of the loop: mRRT's step (the mean geodesic
            distance between neighbouring training samples) is then about 0.14 rad; at 0.05 s
            it is 0.12 rad, with no gain in the learned manifold's accuracy and more samples
            per plan.
        path_points: the stroke's loop is sampled at this many angles to parametrise it by arc
            length.
        control_dt: period of the servo targets (tool IK), held between updates [s]; a whole
            number of physics steps.
        settle: the arm is held at the first target this long before recording starts, so
            that the first sample is a physical rest state (the wipe pad pressed) [s].
    """

    speed: float = 0.1
    dt: float = 0.1
    path_points: int = 4000
    control_dt: float = 0.01
    settle: float = 0.2

    def __post_init__(self) -> None:
        for name in ("speed", "dt", "control_dt", "settle"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise RobotError(f"{name} must be a number > 0; got {v!r}")
            if not math.isfinite(v):
                raise RobotError(f"{name} must be finite; got {v!r}")
        if isinstance(self.path_points, bool) or not isinstance(self.path_points, int):
            raise RobotError(f"path_points must be an integer; got {self.path_points!r}")
        if self.path_points < 2:
            raise RobotError(f"path_points must be >= 2; got {self.path_points}")


def evaluator_for(arm: Arm, t: ArmTask, servo: bool = False) -> ArmEvaluator:
    """The task's evaluator: default resolution, the task's allowed contacts."""
    return ArmEvaluator(arm, ArmEvaluatorConfig(allowed_contacts=t.allowed_contacts, servo=servo))


def _arc(stroke: Stroke, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) points of a stroke relative to the obstacle [m] and (n,) their arc length [m]."""
    theta = np.linspace(stroke.theta0, stroke.theta1, n)
    xy = stroke.loop.point(theta)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    return xy, s


def play(arm: Arm, t: ArmTask, stroke: Stroke, config: RecordConfig | None = None) -> np.ndarray:
    """Play one stroke through the servos and record the joints.

    Every ``control_dt`` the tool target advances along the stroke (minimum-jerk arc length,
    ``press`` below the task's plane, the task's tool orientation), tool IK turns it into servo
    targets, and the servos move the arm in MuJoCo (contacts included: the wipe pad presses on
    the table). The arm starts at the IK solution of the stroke's first point and is held
    there for ``settle`` before recording.

    Returns:
        (T, 7) measured joint angles every ``config.dt`` [rad], the rest pose first.
    """
    cfg = config or RecordConfig()
    m = arm.model
    step = m.opt.timestep
    every, control = (
        _steps(name, v, step) for name, v in (("dt", cfg.dt), ("control_dt", cfg.control_dt))
    )
    xy, s = _arc(stroke, cfg.path_points)
    length = float(s[-1])
    duration = length / cfg.speed
    n_samples = int(math.ceil(duration / cfg.dt))
    n_steps = n_samples * every
    ik, rot = ToolIK(arm), tool_rotation(arm)
    offset = np.array([0.0, 0.0, -t.press])

    def target(time_s: float) -> np.ndarray:
        tau = min(1.0, time_s / duration)
        arc = length * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
        p = np.array([np.interp(arc, s, xy[:, 0]), np.interp(arc, s, xy[:, 1])])
        return t.plane_point(arm, p) + offset

    q = ik.solve(target(0.0), rot, arm.home)
    d = mujoco.MjData(m)
    d.qpos[arm.qpos_index] = ik.solve(target(0.0) - offset, rot, q)  # at rest on the plane
    d.ctrl[:] = q
    mujoco.mj_forward(m, d)
    for _ in range(int(round(cfg.settle / step))):
        mujoco.mj_step(m, d)
    out = [d.qpos[arm.qpos_index].copy()]
    for k in range(n_steps):
        if k % control == 0:  # the target of the coming control period's end
            q = ik.solve(target(min(k + control, n_steps) * step), rot, q)
            d.ctrl[:] = q
        mujoco.mj_step(m, d)
        if (k + 1) % every == 0:
            out.append(d.qpos[arm.qpos_index].copy())
    return np.array(out)


def _steps(name: str, period: float, step: float) -> int:
    """A period [s] as a whole number of physics steps of ``step`` [s]."""
    n = int(round(period / step))
    if n < 1 or abs(n * step - period) > 1e-9 * period:
        raise RobotError(f"{name}={period} s is not a whole number of {step} s physics steps")
    return n


def query_configurations(arm: Arm, t: ArmTask) -> list[dict]:
    """Each query's start and goal as configurations: tool IK on the task's plane exactly
    (no press), the redundancy resolved toward the home pose as in the demonstrations.

    Returns:
        Per query {"label", "start_xy", "goal_xy" (relative to the obstacle [m]), "start",
        "goal" ((7,) lists [rad])}.
    """
    ik, rot = ToolIK(arm), tool_rotation(arm)
    out = []
    for qu in t.queries:
        ends = [ik.solve(t.plane_point(arm, p), rot, arm.home) for p in (qu.start, qu.goal)]
        out.append(
            {
                "label": qu.label,
                "start_xy": list(qu.start),
                "goal_xy": list(qu.goal),
                "start": ends[0].tolist(),
                "goal": ends[1].tolist(),
            }
        )
    return out


def record(
    arm: Arm, name: str, config: RecordConfig | None = None, evaluator: ArmEvaluator | None = None
) -> Demonstrations:
    """Record a task's demonstrations (one trajectory per stroke) and its queries.

    Every consecutive transition of every trajectory must be valid for the task's evaluator
    (collisions with the table, the obstacle and the arm itself at the evaluator's resolution,
    joint limits), and each trajectory must keep its constraint within :data:`DEMO_LIMITS`.

    Args:
        arm: the arm.
        name: "carry" or "wipe".
        config: playback settings.
        evaluator: the judge (default :func:`evaluator_for` the task).

    Returns:
        Demonstrations with the arm's joint names; ``metadata`` holds the robot ("arm"), the
        task's plane and press, the playback settings, each trajectory's violation and the
        queries (:func:`query_configurations`).

    Raises:
        RobotError: a transition is invalid or a demonstration violates its constraint by more
            than the limit.
    """
    t = task(name)
    cfg = config or RecordConfig()
    ev = evaluator or evaluator_for(arm, t)
    trajs, viol = [], []
    for stroke in t.strokes:
        traj = play(arm, t, stroke, cfg)
        res = ev.evaluate(traj[:-1], traj[1:])
        if not bool(res.valid.all()):
            bad = sorted({r for r in res.reasons if r != "ok"})
            raise RobotError(
                f"{name} demonstration {stroke.label!r} has invalid transitions: {bad}"
            )
        v = violation(arm, t, traj, ev.config.resolution)
        for q, limit in DEMO_LIMITS.items():
            if q in v.values and v.max(q) > limit:
                raise RobotError(
                    f"{name} demonstration {stroke.label!r}: {q} reaches {v.max(q):.3g}, more "
                    f"than the limit {limit}"
                )
        trajs.append(traj)
        viol.append({"label": stroke.label, **v.summary()})
    meta = {
        "robot": "arm",
        "description": t.description,
        "constraint": t.constraint,
        "height_m": t.height,
        "press_m": t.press,
        "strokes": [
            {"label": s.label, "loop": asdict(s.loop), "theta0": s.theta0, "theta1": s.theta1}
            for s in t.strokes
        ],
        "record": asdict(cfg),
        "evaluator": {
            "resolution": ev.config.resolution,
            "allowed_contacts": [list(p) for p in ev.config.allowed_contacts],
        },  # fmt: skip
        "violation": viol,
        "queries": query_configurations(arm, t),
        "made_by": "python -m robots.arm demos (robots/arm/demonstrations.py)",
    }
    return Demonstrations(
        name, JOINTS, float(cfg.dt), trajs, meta, labels=[s.label for s in t.strokes]
    )


def save_demonstrations(demos: Demonstrations, path: str | os.PathLike | None = None) -> Path:
    """Write arm demonstrations (default ``DATA_DIR/<task>.json``)."""
    path = Path(path) if path is not None else DATA_DIR / f"{demos.task}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    return save(demos, path, joint_names=JOINTS)


def load_demonstrations(source: str | os.PathLike) -> Demonstrations:
    """Arm demonstrations from a shipped task's name ("carry", "wipe") or a file path,
    validated against the arm's joint names.

    Raises:
        DemonstrationFormatError: the file is missing or invalid.
    """
    s = os.fspath(source)
    shipped = DATA_DIR / f"{s}.json"
    return read(shipped if shipped.is_file() else s, joint_names=JOINTS)


__all__ = [
    "DATA_DIR",
    "DEMO_LIMITS",
    "RecordConfig",
    "evaluator_for",
    "play",
    "query_configurations",
    "record",
    "save_demonstrations",
    "load_demonstrations",
]
