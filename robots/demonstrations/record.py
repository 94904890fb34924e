"""Play a task's keyframes through the servos in MuJoCo and record the joints every 5 ms."""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from ..sim import LegIK, Robot, RolloutEvaluator
from .tasks import Keyframe, MotionSpec, sole_offsets


def play(
    robot: Robot, task: MotionSpec, keyframes: tuple[Keyframe, ...] | None = None
) -> np.ndarray:
    """Simulate the robot following the task's sole keyframes from the standing pose.

    Every 5 ms the sole targets are interpolated, solved by leg IK into servo targets and sent
    to the servos; the measured planning joints are recorded after each step.

    Returns:
        (T, 10) joint trajectory, T = duration / dt + 1 (the standing pose first) [rad].
    """
    m = robot.model
    dt = m.opt.timestep
    n = int(round(task.duration / dt))
    ik = LegIK(robot)
    base = ik.sole_positions(robot.stand)
    t = (np.arange(n) + 1) * dt
    offsets = sole_offsets(task, t, keyframes)
    targets, q = [], robot.stand.copy()
    for k in range(n):
        q = ik.solve(base + offsets[k], q)
        targets.append(q)
    d = mujoco.MjData(m)
    d.qpos[:] = robot.place_on_foot(robot.stand).qpos
    d.ctrl[:] = robot.full(robot.stand)
    mujoco.mj_forward(m, d)
    out = [robot.stand.copy()]
    cols = 7 + robot.planning_index
    for k in range(n):
        d.ctrl[:] = robot.full(targets[k])
        mujoco.mj_step(m, d)
        out.append(d.qpos[cols].copy())
    return np.array(out)


@dataclass
class Check:
    """The evaluator's verdict on a recorded demonstration.

    Attributes:
        valid: every consecutive transition was valid.
        reasons: reason of each transition.
        end_support: support phase at the end of the last transition.
    """

    valid: bool
    reasons: list[str]
    end_support: str


def check(evaluator: RolloutEvaluator, traj: np.ndarray) -> Check:
    """Evaluate every consecutive transition q_i -> q_{i+1} of a (T, 10) trajectory (batched)."""
    res = evaluator.evaluate(traj[:-1], traj[1:])
    return Check(bool(res.valid.all()), res.reasons, res.support[-1])


def perturb(task: MotionSpec, rng: np.random.Generator, sigma: float) -> tuple[Keyframe, ...]:
    """Keyframes with N(0, sigma^2) noise on every sole offset after the standing one [m]."""
    out = [task.keyframes[0]]
    for k in task.keyframes[1:]:
        noise = rng.normal(0.0, sigma, (2, 3))
        out.append(
            replace(k, left=tuple(np.add(k.left, noise[0])), right=tuple(np.add(k.right, noise[1])))
        )
    return tuple(out)
