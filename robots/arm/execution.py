"""Execute an arm path as one continuous motion through its position servos in MuJoCo: the
path timed segment by segment (the fastest joint at a fraction of its speed limit), the servo
targets interpolated at every physics step, contacts, speed limits and the final settle judged
in physics, and the tracking error and the task's constraint measured on the executed
configurations (what the demonstrations' own violation is measured on)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..exceptions import RobotError
from ..sim import ExecutionConfig, TimedTrajectory
from .evaluation import ArmEvaluator
from .robot import Arm
from .tasks import ArmTask, violation


@dataclass(frozen=True)
class ArmExecution:
    """The outcome of executing a path.

    Attributes:
        valid: no contact outside the allowed ones, no joint over its speed limit, settled at
            the last vertex.
        reason: "ok", "collision: <geom>/<geom>", "speed limit: <joint>", "did not settle".
        failed_segment: index of the path segment where it failed, or None.
        tracking_error: largest |measured - commanded| joint angle along the motion [rad].
        task_error: distance of the tool site from ``target`` at the end [m], or None.
        violation: the task's constraint along the executed configurations
            ({quantity: {"max", "mean"}}), or None without a task.
        qpos: (S, 7) the measured joint angles after every physics step [rad].
    """

    valid: bool
    reason: str
    failed_segment: int | None
    tracking_error: float
    task_error: float | None
    violation: dict | None
    qpos: np.ndarray


def segment_times(arm: Arm, path: np.ndarray, config: ExecutionConfig) -> np.ndarray:
    """(T - 1,) durations of a path's segments [s]: the fastest joint at
    ``config.speed_fraction`` of its speed limit, at least ``config.min_segment_time``."""
    limit = config.speed_fraction * (
        arm.max_speed if config.max_speed is None else np.full(arm.dim, config.max_speed)
    )
    moves = np.abs(np.diff(path, axis=0)) / limit
    return np.maximum(moves.max(axis=1), config.min_segment_time)


def timed_trajectory(arm: Arm, path, config: ExecutionConfig | None = None) -> TimedTrajectory:
    """The servo targets :func:`execute` commands for a path, at every physics step: each
    segment timed by :func:`segment_times`, its targets interpolated linearly from vertex to
    vertex, then the final hold at the last vertex (``config.hold_time``). No compensation
    (``offsets`` None: the arm's stiff servos get none).

    Args:
        arm: the arm.
        path: (T, 7) configurations [rad], T >= 1, within the joint limits.
        config: timing (``speed_fraction``, ``min_segment_time``, ``hold_time``,
            ``max_speed``).

    Returns:
        A :class:`robots.sim.TimedTrajectory` of the arm's joints (row 0: the first vertex at
        t = 0; dt: the model's timestep), which ``robots.sim.save_trajectory`` writes.

    Raises:
        RobotError: a path of the wrong shape or outside the joint limits.
    """
    cfg = config or ExecutionConfig()
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != arm.dim or len(p) < 1:
        raise RobotError(f"path must have shape (T, {arm.dim}) with T >= 1; got {p.shape}")
    arm.check(p, "path")
    h = float(arm.model.opt.timestep)
    times = segment_times(arm, p, cfg) if len(p) > 1 else np.zeros(0)
    plan = [(i, p[i], p[i + 1], max(1, math.ceil(times[i] / h))) for i in range(len(p) - 1)]
    plan.append((len(p) - 1, p[-1], p[-1], max(1, math.ceil(cfg.hold_time / h))))
    rows, segs = [p[0]], [0]
    for seg, qa, qb, n in plan:
        for k in range(n):
            rows.append(qa + (k + 1) / n * (qb - qa))
            segs.append(seg)
    steps = np.array([n for *_, n in plan[:-1]], dtype=float)
    return TimedTrajectory(
        time=np.arange(len(rows)) * h,
        targets=np.array(rows),
        segment=np.array(segs),
        joint_names=tuple(arm.joint_names),
        path=p.copy(),
        vertex_times=np.concatenate([[0.0], np.cumsum(steps)]) * h,
        dt=h,
        config=cfg,
        offsets=None,
    )


def execute(
    arm: Arm,
    path,
    config: ExecutionConfig | None = None,
    evaluator: ArmEvaluator | None = None,
    task: ArmTask | None = None,
    target=None,
) -> ArmExecution:
    """Run a path (T, 7) [rad] through the servos, from rest at its first vertex.

    The compensation fields of :class:`robots.sim.ExecutionConfig` do not apply to the arm
    (its position servos are stiff against its own weight; the tracking error says how stiff).

    Args:
        arm: the arm.
        path: (T, 7) configurations [rad], T >= 1.
        config: timing (``speed_fraction``, ``min_segment_time``, ``hold_time``,
            ``max_speed``).
        evaluator: whose allowed contacts and settle tolerances judge the motion (default
            the plain :class:`ArmEvaluator`).
        task: the task whose known constraint is measured along the executed motion.
        target: (3,) tool-site target, world frame [m], for ``task_error``.

    Raises:
        RobotError: a path of the wrong shape or outside the joint limits.
    """
    traj = timed_trajectory(arm, path, config)
    return execute_trajectory(arm, traj, evaluator, task, target)


def execute_trajectory(
    arm: Arm,
    trajectory: TimedTrajectory,
    evaluator: ArmEvaluator | None = None,
    task: ArmTask | None = None,
    target=None,
) -> ArmExecution:
    """Run timed servo targets (:func:`timed_trajectory`, or an exported file read back by
    ``robots.sim.load_trajectory``) from rest at row 0, one physics step per row, judged as
    :func:`execute` judges a path; the settle test is at the last row's target.

    Raises:
        RobotError: a trajectory of other joints or another timestep, or targets outside the
            joint limits.
    """
    ev = evaluator or ArmEvaluator(arm)
    m = arm.model
    h = float(m.opt.timestep)
    tr = trajectory
    if tuple(tr.joint_names) != tuple(arm.joint_names):
        raise RobotError(
            f"the trajectory drives {list(tr.joint_names)}; the arm's joints are "
            f"{list(arm.joint_names)}"
        )
    if abs(tr.dt - h) > 1e-12 * h:
        raise RobotError(f"the trajectory's dt is {tr.dt} s; the arm steps at {h} s")
    cmds = arm.check(np.asarray(tr.targets, dtype=float), "trajectory target")
    d = mujoco.MjData(m)
    d.qpos[arm.qpos_index] = cmds[0]
    d.ctrl[:] = cmds[0]
    mujoco.mj_forward(m, d)
    out, track = [], 0.0
    reason, failed = "ok", None
    for cmd, seg in zip(cmds[1:], tr.segment[1:], strict=True):
        d.ctrl[:] = cmd
        mujoco.mj_step(m, d)
        q = d.qpos[arm.qpos_index].copy()
        out.append(q)
        track = max(track, float(np.abs(q - cmd).max()))
        hit = ev._contact(d)
        if hit:
            reason, failed = f"collision: {hit}", int(seg)
            break
        fast = np.flatnonzero(np.abs(d.qvel[arm.dof_index]) > arm.max_speed)
        if len(fast):
            reason, failed = f"speed limit: {arm.joint_names[int(fast[0])]}", int(seg)
            break
    if failed is None:
        q, v = d.qpos[arm.qpos_index], d.qvel[arm.dof_index]
        c = ev.config
        if np.abs(q - cmds[-1]).max() > c.settle_tol or np.abs(v).max() > c.settle_speed:
            reason, failed = "did not settle", int(tr.segment[-1])
    qpos = np.array(out)
    err = None
    if target is not None:
        tgt = np.asarray(target, dtype=float)
        if tgt.shape != (3,) or not np.isfinite(tgt).all():
            raise RobotError(f"target must be a finite (3,) position [m]; got {target!r}")
        err = float(np.linalg.norm(arm.tool_pose(qpos[-1])[0] - tgt))
    v = None if task is None else violation(arm, task, qpos, np.inf).summary()
    return ArmExecution(failed is None, reason, failed, track, err, v, qpos)


__all__ = ["ArmExecution", "segment_times", "timed_trajectory", "execute", "execute_trajectory"]
