"""The servo model: rate-limited targets (the 7.48 rad/s clamp) and a joint's step response.

The MJCF's position actuators apply tau = kv (P (q* - q) - qdot) with P = kp / kv = 10 1/s,
kv = 2 N m s/rad and |tau| <= 2 N m: the Webots P loop that commands a joint velocity, tracked
with at most 2 N m. Its 7.48 rad/s velocity clamp cannot live in a linear actuator; it is
emulated by the target: it may lead the start by at most v / P + v t (v = 7.48 rad/s). A clamped
P servo is unsaturated while |q* - q| < v / P = 0.748 rad, so small steps stay pure P steps;
for a larger step the unclamped servo following this target lags it by exactly v / P and so
moves at exactly v, as the clamped servo does, until it is within v / P of the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .khr2hv import Humanoid

MAX_SPEED = 7.48  # [rad/s], 60 deg / 0.14 s, the KRS-788HV rating of the Webots model
P_GAIN = 10.0  # [1/s], Webots' default controlP; kp / kv of the MJCF's position actuators


def servo_targets(
    full_from: np.ndarray,
    full_to: np.ndarray,
    nstep: int,
    dt: float,
    ramp_steps: int = 0,
    max_speed: float = MAX_SPEED,
    gain: float = P_GAIN,
) -> np.ndarray:
    """Servo targets for each control step of a motion from full_from toward full_to.

    Args:
        full_from: (B, J) start targets [rad].
        full_to: (B, J) final targets [rad].
        nstep: control steps.
        dt: control period [s].
        ramp_steps: 0 for a step command, else ramp linearly over this many steps.
        max_speed: the servos' velocity clamp [rad/s].
        gain: the servos' P gain [1/s].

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
    robot: Humanoid, joint: str = "l_shoulder_pitch", step: float = 0.3, duration: float = 1.0
) -> StepResponse:
    """Stand the robot, command ``joint`` a step of ``step`` rad (through the velocity clamp),
    record every 5 ms step.

    Args:
        robot: the humanoid.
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
    q0 = d.qpos[7 + j]
    n = int(round(duration / m.opt.timestep))
    goal = ctrl.copy()
    goal[j] += step
    targets = servo_targets(ctrl[None], goal[None], n, m.opt.timestep)[0]
    t, q, v = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        d.ctrl[:] = targets[k]
        mujoco.mj_step(m, d)
        t[k], q[k], v[k] = (k + 1) * m.opt.timestep, d.qpos[7 + j] - q0, d.qvel[6 + j]
    reached = np.flatnonzero(np.abs(q) >= 0.632 * abs(step))
    tau = float(t[reached[0]]) if len(reached) else float("nan")
    return StepResponse(t, q, step, tau, float(np.abs(v).max()))
