"""Servo sag compensation: the servo commands that hold the robot at each vertex of a path.

A position servo holds a joint where its torque balances the load: with the MJCF actuator
tau = kp (c - q) - kv qdot, at rest q = c - tau / kp, so under gravity and contact loads a
servo commanded to a vertex stops short of it by tau / kp (a few hundredths of a radian for a
small robot's hobby servos: millimetres at the foot). To reach the vertex q_v the command must be

    c_v = q_v + tau(q_v) / kp,

with tau(q_v) the actuator torques that hold the robot still at q_v. They are measured in
MuJoCo, not guessed: the robot is placed statically at q_v on its lower foot (as the evaluator
places an expansion's start), held at the command c for ``settle_time`` and the steady-state
actuator forces tau are read at the end. Starting from c = q_v, each round sets
c <- clip(q_v + tau / kp) to the joint limits; the fixed point holds the robot at q_v (the
rounds converge fast: tau changes little over the few hundredths of a radian that c moves).

The static offsets cannot see the motion: the servos lag a moving command (a P loop of
gain kp / kv), so a swing foot touches down a few millimetres from where the joints would have put
it, and friction then holds it there. The *landing correction* (:func:`learn_landing`)
measures that: it runs the motion in MuJoCo, takes the swing sole's end error e (stance frame;
x and y only where both soles end on the floor) against the last vertex's own kinematic swing
position, and adds to the commands the joint
correction d = -J^T (J J^T + lambda I)^{-1} e (J the swing sole's kinematic Jacobian at the
last vertex), faded in along the path (weight 0 at the start, 1 at the last vertex); a
correction is kept only if the motion executes (or now executes) and lands closer (a refused
one is halved for the next rehearsal). Where the task ends in double support and the swing
sole ends unloaded (the static offsets hold a goal whose sole is a millimetre above the floor
up there), the correction also aims it ``PRESS`` below the floor, so that it carries weight.
It is iterative learning control on rehearsals of the same motion in the simulator.

The offsets c_v - q_v change what the servos are told, not the path: the planned vertices (on
the learned manifold) stay what they are and are what the robot's joints reach. A vertex whose
settling tips the robot over (root tilt above ``max_tilt_deg``) keeps the offset of the last
round that did not, or none.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from .model import Robot
from .rollout import FULL
from .support import BySide

MAX_TILT_DEG = 20.0
"""A settling rollout whose root body ends tilted more than this is not a steady state [deg]."""


def servo_offsets(
    robot: Robot,
    path,
    iterations: int = 3,
    settle_time: float = 0.3,
    max_tilt_deg: float = MAX_TILT_DEG,
) -> np.ndarray:
    """Per vertex, the command offsets c_v - full(q_v) that hold the robot at q_v.

    Args:
        robot: the robot (its model, placement and actuator gains).
        path: (T, dim) planning configurations [rad], within the joint limits.
        iterations: rounds of the fixed point c <- q_v + tau / kp (>= 1).
        settle_time: time each round holds the command before reading tau [s].
        max_tilt_deg: a round whose root body ends tilted more than this is ignored [deg].

    Returns:
        (T, J) offsets [rad] for all J actuated joints, such that full(q_v) + offset lies within
        the joint limits.
    """
    path = np.asarray(robot.check(np.atleast_2d(np.asarray(path, dtype=float)), "path"))
    m = robot.model
    dt = float(m.opt.timestep)
    nstep = max(1, math.ceil(settle_time / dt - 1e-9))
    kp = m.actuator_gainprm[:, 0].copy()  # (J,) [N m / rad]
    full = robot.full(path)  # (T, J)
    d = mujoco.MjData(m)
    init = np.empty((len(path), mujoco.mj_stateSize(m, FULL)))
    for i, q in enumerate(path):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = robot.place_on_foot(q).qpos
        d.qpos[robot.qpos_index] = full[i]
        d.qvel[:] = 0
        mujoco.mj_getState(m, d, init[i], FULL)
    qpos0 = 1  # FULL state: [time, qpos, qvel, act, ...]
    r = qpos0 + robot.root_qpos
    offsets = np.zeros_like(full)
    for _ in range(iterations):
        cmd = full + offsets
        ctrl = np.repeat(cmd[:, None, :], nstep, axis=1)  # (T, nstep, J)
        state, _ = mj_rollout.rollout(m, d, init, ctrl)
        tau = np.empty_like(full)
        upright = np.empty(len(path), dtype=bool)
        for i in range(len(path)):
            mujoco.mj_setState(m, d, state[i, -1], FULL)
            d.ctrl[:] = cmd[i]  # the state holds no controls
            mujoco.mj_forward(m, d)
            tau[i] = d.actuator_force
            w, x, y, _z = state[i, -1, r + 3 : r + 7]
            up_z = 1.0 - 2.0 * (x * x + y * y)  # z of the root's z axis
            upright[i] = math.degrees(math.acos(min(1.0, max(-1.0, up_z)))) <= max_tilt_deg
        new = np.clip(full + tau / kp, robot.lower, robot.upper) - full
        offsets = np.where(upright[:, None], new, offsets)
    return offsets


def swing_kinematics(robot: Robot, q, stance) -> np.ndarray:
    """(3,) the swing sole's centre in the stance frame at planning configuration q (dim,)
    [rad], by the model's kinematics [m] (the frame of :func:`robots.sim.relative_swing`)."""
    from .execution import relative_swing

    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.qpos(robot.full(np.asarray(q, dtype=float)))
    mujoco.mj_kinematics(m, d)
    feet = BySide()
    for side, sid in robot.sites.items():
        t = np.eye(4)
        t[:3, :3], t[:3, 3] = d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid]
        feet[side] = t
    return relative_swing(feet, stance)[0]


def swing_jacobian(robot: Robot, q, stance, step: float = 1e-6) -> np.ndarray:
    """(3, dim) d swing_kinematics / dq at q (dim,) by central differences [m/rad].

    Args:
        robot: the robot.
        q: (dim,) planning configuration [rad].
        stance: the stance foot ("l"/"r" or a :class:`Support` side).
        step: difference step [rad] (the error is O(step^2), far below a micrometre).
    """
    q = np.asarray(q, dtype=float)
    cols = []
    for j in range(len(q)):
        e = np.zeros_like(q)
        e[j] = step
        hi, lo = swing_kinematics(robot, q + e, stance), swing_kinematics(robot, q - e, stance)
        cols.append((hi - lo) / (2 * step))
    return np.stack(cols, 1)


def fade_in(path) -> np.ndarray:
    """(T,) weights of a correction along a (T, dim) path: the path's cumulative length (largest
    joint change per segment) over its total, 0 at the start and 1 at the end."""
    p = np.asarray(path, dtype=float)
    seg = np.abs(np.diff(p, axis=0)).max(1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    return cum / cum[-1] if cum[-1] > 0 else np.ones(len(p))


PRESS = 1e-3
"""Where a task ends in double support and the swing sole ends unloaded, the landing
correction aims it this far below the floor, so that it carries weight [m]."""


def learn_landing(
    robot: Robot,
    trajectory,
    run,
    stance,
    iterations: int,
    end_support=None,
    damping: float = 1e-6,
):
    """The landing correction (module docstring): rehearse, measure, correct, keep the best.

    The error is the swing sole's end position against the last vertex's kinematics, in x and
    y where both soles end down (z cannot move on the floor), in x, y and z otherwise. Where
    ``end_support`` is "double" and a rehearsal ends on one foot (the swing sole hovers, or
    touches without load), its z error is measured against ``PRESS`` below the floor instead.
    A rehearsal is better if it executes where the best did not, or executes as well and lands
    closer (x and y for a double-support end, else x, y and z); without an ``end_support`` it
    must also end in the same support as the first.

    Args:
        robot: the robot.
        trajectory: the statically compensated :class:`~robots.sim.TimedTrajectory`.
        run: ``run(trajectory) -> ExecutionResult``, one rehearsal in MuJoCo.
        stance: the stance foot; the other is the swing foot.
        iterations: corrections tried (>= 0).
        end_support: the support the motion must end in, or None.
        damping: lambda of the damped least squares [m^2].

    Returns:
        (trajectory, result): the best rehearsal (the first where no correction helped).
    """
    from .execution import time_path

    best_traj = trajectory
    best = run(trajectory)
    support_wrong = not best.valid and best.reason.startswith("wrong support")
    if iterations < 1 or trajectory.offsets is None or not (best.valid or support_wrong):
        return best_traj, best
    path = trajectory.path
    want_double = end_support is not None and str(end_support) == "double"
    first_support = best.end_support
    goal = swing_kinematics(robot, path[-1], stance)  # (3,)
    jac = swing_jacobian(robot, path[-1], stance)  # (3, dim)
    w = fade_in(path)[:, None]  # (T, 1)
    base, delta = trajectory.offsets, np.zeros(robot.dim)
    full = robot.full(path)

    def residual(res) -> np.ndarray:
        """The error to correct: (2,) x, y, or (3,) with z."""
        e = res.swing_position - goal
        if str(res.end_support) == "double":
            return e[:2]
        if want_double:
            e[2] = res.swing_position[2] + PRESS
        return e

    def key(res) -> tuple[bool, float]:
        e = res.swing_position - goal
        k = 2 if want_double or str(res.end_support) == "double" else 3
        return (not res.valid, float(np.linalg.norm(e[:k])))

    scale = 1.0
    for _ in range(iterations):
        e = residual(best)
        jk = jac[: len(e)]
        gain = jk.T @ np.linalg.inv(jk @ jk.T + damping * np.eye(len(e)))  # (dim, k)
        step = delta - scale * (gain @ e)
        offsets = np.clip(full + base + w * robot.full(step), robot.lower, robot.upper) - full
        cand = time_path(robot, path, trajectory.config, offsets=offsets)
        res = run(cand)
        same = end_support is not None or res.end_support == first_support
        if not same or key(res) >= key(best):
            scale *= 0.5  # refused: try half the correction next
            continue
        best_traj, best, delta, scale = cand, res, step, 1.0
    return best_traj, best


__all__ = [
    "servo_offsets",
    "learn_landing",
    "swing_kinematics",
    "swing_jacobian",
    "fade_in",
    "MAX_TILT_DEG",
    "PRESS",
]
