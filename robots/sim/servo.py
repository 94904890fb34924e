"""The servo model: rate-limited targets (a velocity clamp) and a joint's step response.

An MJCF position actuator applies tau = kv (P (q* - q) - qdot) with P = kp / kv
(``Robot.servo_gain``, read from the model): a P loop that commands a joint velocity. A servo's
velocity clamp v (``Robot.max_speed``) cannot live in a linear actuator; it is emulated by the
target: it may lead the start by at most v / P + v t. A clamped P servo is unsaturated while
|q* - q| < v / P, so small steps stay pure P steps; for a larger step the unclamped servo
following this target lags it by exactly v / P and so moves at exactly v, as the clamped servo
does, until it is within v / P of the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .model import Robot


def servo_targets(
    full_from: np.ndarray,
    full_to: np.ndarray,
    nstep: int,
    dt: float,
    ramp_steps: int,
    max_speed: float,
    gain,
) -> np.ndarray:
    """Servo targets for each control step of a motion from full_from toward full_to.

    Args:
        full_from: (B, J) start targets [rad].
        full_to: (B, J) final targets [rad].
        nstep: control steps.
        dt: control period [s].
        ramp_steps: 0 for a step command, else ramp linearly over this many steps.
        max_speed: the servos' velocity clamp [rad/s].
        gain: the servos' P gain, a number or (J,) per joint [1/s].

    Returns:
        (B, nstep, J) targets; the target after step k is at most
        max_speed ((k+1) dt + 1 / gain) away from full_from.
    """
    k = np.arange(1, nstep + 1)[None, :, None]
    delta = (full_to - full_from)[:, None, :]
    frac = np.minimum(k / ramp_steps, 1.0) if ramp_steps > 0 else 1.0
    reach = max_speed * (k * dt + 1.0 / gain)
    return full_from[:, None, :] + np.clip(frac * delta, -reach, reach)


@dataclass
class StepResponse:
    """A joint's response to a step of its servo target.

    Attributes:
        time: (T,) time after the step [s].
        angle: (T,) joint angle minus its start [rad].
        step: commanded step [rad].
        time_constant: first time the response reaches 63.2 % of the step [s].
        peak_speed: largest joint speed [rad/s].
    """

    time: np.ndarray
    angle: np.ndarray
    step: float
    time_constant: float
    peak_speed: float


def step_response(
    robot: Robot, joint: str, step: float = 0.3, duration: float = 1.0
) -> StepResponse:
    """Stand the robot, command ``joint`` a step of ``step`` rad (through the velocity clamp),
    record every timestep.

    Args:
        robot: the robot.
        joint: an actuated joint (an arm joint disturbs the balance least).
        step: step of the target [rad].
        duration: recording time [s].
    """
    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.place_on_foot(robot.stand).qpos
    ctrl = robot.full(robot.stand)
    d.ctrl[:] = ctrl
    mujoco.mj_forward(m, d)
    mujoco.mj_step(m, d, nstep=int(0.5 / m.opt.timestep))  # settle
    j = robot.joint_names.index(joint)
    qa, va = robot.qpos_index[j], robot.dof_index[j]
    q0 = d.qpos[qa]
    n = int(round(duration / m.opt.timestep))
    goal = ctrl.copy()
    goal[j] += step
    targets = servo_targets(
        ctrl[None], goal[None], n, m.opt.timestep, 0, robot.max_speed, robot.servo_gain
    )[0]
    t, q, v = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        d.ctrl[:] = targets[k]
        mujoco.mj_step(m, d)
        t[k], q[k], v[k] = (k + 1) * m.opt.timestep, d.qpos[qa] - q0, d.qvel[va]
    reached = np.flatnonzero(np.abs(q) >= 0.632 * abs(step))
    tau = float(t[reached[0]]) if len(reached) else float("nan")
    return StepResponse(t, q, step, tau, float(np.abs(v).max()))
