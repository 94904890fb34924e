"""Demonstration families: one recorded trajectory per value of a task parameter (issue 10).

For step, kick and backstep, the keyframes of the shipped task with one offset varied:

- ``step``: ``step_length`` [m], how far the left sole swings forward (nominal 0.04);
- ``kick``: ``kick_reach`` [m], the left sole's forward offset at the end of the kick, from the
  standing pose (nominal 0.06);
- ``backstep``: ``backstep_length`` [m], how far the left sole moves back (nominal 0.04).

The values are commanded sole offsets in the torso frame; the recorded foot moves somewhat less
(servo lag and compliance), and the measured forward displacement of the left sole at the end,
robot placed on the right foot, is kept as ``metadata["parameter"]["measured_m"]``. Each
trajectory is played like the shipped demonstrations (smoothstep keyframes, leg IK, servos in
MuJoCo, 5 ms) without perturbation, and kept only if the evaluator passes every transition and
the motion ends in the task's support phase. The shipped values lie inside the feasible range
found by :func:`scan` (``metadata["parameter"]["feasible"]``, with what fails beyond it). Step
length 0.0125-0.05 m, kick reach -0.06-0.095 m, backstep length 0-0.05 m: every upper end is the
left leg's IK reach, not balance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..exceptions import RobotError
from ..sim import Robot, RolloutEvaluator
from .data import Demonstrations, keyframe_to_json
from .diagnostics import diagnose
from .record import check, play
from .tasks import BACKSTEP_TASK, KICK_TASK, STEP_TASK, Keyframe, MotionSpec


def _set_x(k: Keyframe, left: float | None = None, right: float | None = None) -> Keyframe:
    lx = k.left[0] if left is None else left
    rx = k.right[0] if right is None else right
    return replace(k, left=(lx, *k.left[1:]), right=(rx, *k.right[1:]))


def step_motion(length: float) -> MotionSpec:
    """The step with the left sole swinging ``length`` forward [m] (0.04: the shipped step)."""
    k = list(STEP_TASK.keyframes)
    k[3], k[4] = _set_x(k[3], length), _set_x(k[4], length)
    k[5] = _set_x(k[5], length / 2, -length / 2)
    return replace(STEP_TASK, keyframes=tuple(k))


def kick_motion(reach: float) -> MotionSpec:
    """The kick ending with the left sole ``reach`` ahead of standing [m] (0.06: shipped)."""
    k = list(KICK_TASK.keyframes)
    k[3] = _set_x(k[3], reach)
    return replace(KICK_TASK, keyframes=tuple(k))


def backstep_motion(length: float) -> MotionSpec:
    """The backstep with the left sole moving ``length`` back [m] (0.04: shipped)."""
    k = list(BACKSTEP_TASK.keyframes)
    k[3], k[4] = _set_x(k[3], -length), _set_x(k[4], -length)
    k[5] = _set_x(k[5], -length / 2, length / 2)
    return replace(BACKSTEP_TASK, keyframes=tuple(k))


@dataclass(frozen=True)
class FamilySpec:
    """How a task's family is made.

    Attributes:
        task: task name.
        parameter: the parameter's name ("step_length").
        unit: its unit.
        nominal: the shipped demonstration's value.
        values: the shipped family's values, ascending.
        motion: builds the keyframes for a value.
        description: what the parameter is.
        feasible: (lo, hi) the range found valid by :func:`scan` [unit].
        feasibility: what the scan found at and beyond the range's ends.
    """

    task: str
    parameter: str
    unit: str
    nominal: float
    values: tuple[float, ...]
    motion: Callable[[float], MotionSpec]
    description: str
    feasible: tuple[float, float]
    feasibility: str


FAMILIES = {
    "step": FamilySpec(
        "step",
        "step_length",
        "m",
        0.04,
        (0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05),
        step_motion,
        "commanded forward swing of the left sole, torso frame",
        (0.0125, 0.05),
        "0.0125 to 0.05 valid (and 0); 0.005 and 0.01 end on the right foot (the sole does not "
        "come down flat); 0.051 and beyond: out of the left leg's IK reach",
    ),
    "kick": FamilySpec(
        "kick",
        "kick_reach",
        "m",
        0.06,
        (0.0, 0.015, 0.03, 0.045, 0.06, 0.075, 0.09),
        kick_motion,
        "commanded forward offset of the left sole at the end of the kick, torso frame",
        (-0.06, 0.095),
        "-0.06 (the least tried) to 0.095 valid; 0.1 and beyond: out of the left leg's IK reach",
    ),
    "backstep": FamilySpec(
        "backstep",
        "backstep_length",
        "m",
        0.04,
        (0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05),
        backstep_motion,
        "commanded backward move of the left sole, torso frame",
        (0.0, 0.05),
        "0 to 0.05 valid; 0.055 and beyond: out of the left leg's IK reach",
    ),
}


def try_value(robot: Robot, spec: FamilySpec, value: float, evaluator: RolloutEvaluator):
    """Play one value; return (trajectory or None, why it failed or "ok")."""
    motion = spec.motion(value)
    try:
        traj = play(robot, motion)
    except RobotError as e:
        return None, f"IK: {e}"[:80]
    v = check(evaluator, traj)
    if not v.valid:
        bad = sorted({r for r in v.reasons if r != "ok"})
        return None, f"invalid transitions: {bad}"
    if v.end_support != motion.end_support:
        return None, f"ends in {v.end_support} support, not {motion.end_support}"
    return traj, "ok"


def scan(
    robot: Robot, task: str, values, evaluator: RolloutEvaluator | None = None
) -> dict[float, str]:
    """The evaluator's verdict ("ok" or why not) on each value of a task's parameter."""
    ev = evaluator or RolloutEvaluator(robot)
    return {float(v): try_value(robot, FAMILIES[task], float(v), ev)[1] for v in values}


def forward_displacement(robot: Robot, traj: np.ndarray, dt: float) -> float:
    """Forward move of the left sole from the first to the last sample, on the right foot [m]."""
    dg = diagnose(robot, traj, dt)
    return float(dg.left_sole[-1, 0] - dg.left_sole[0, 0])


def generate_family(
    robot: Robot,
    task: str,
    values: tuple[float, ...] | None = None,
    evaluator: RolloutEvaluator | None = None,
) -> Demonstrations:
    """Record a task's family, one trajectory per value (ascending), all checked.

    Raises:
        RobotError: a value fails (its reason in the message); choose values inside the
            feasible range.
    """
    if task not in FAMILIES:
        raise RobotError(f"no family for task {task!r}; choose one of {sorted(FAMILIES)}")
    spec = FAMILIES[task]
    vals = tuple(sorted(float(v) for v in (values or spec.values)))
    ev = evaluator or RolloutEvaluator(robot)
    dt = float(robot.model.opt.timestep)
    trajs, kfs, measured = [], [], []
    for v in vals:
        traj, why = try_value(robot, spec, v, ev)
        if traj is None:
            raise RobotError(f"{task} family: {spec.parameter}={v} {spec.unit} fails: {why}")
        trajs.append(traj)
        kfs.append(spec.motion(v).keyframes)
        measured.append(round(forward_displacement(robot, traj, dt), 6))
    motion = spec.motion(spec.nominal)
    meta = {
        "parameter": {
            "name": spec.parameter,
            "unit": spec.unit,
            "description": spec.description,
            "nominal": spec.nominal,
            "feasible": list(spec.feasible),
            "feasibility": spec.feasibility,
            "measured_m": measured,
            "measured": "forward displacement of the left sole, first to last sample, "
            "robot placed on the right foot (kinematics)",
        },
        "end_support": motion.end_support,
        "description": f"{motion.description}; one trajectory per {spec.parameter}",
        "motion": task,
        "duration_s": motion.duration,
        "keyframes": [keyframe_to_json(k) for k in motion.keyframes],
        "perturbation": "none",
        "made_by": "python -m robots.demonstrations --families (robots/demonstrations/families.py)",
    }
    return Demonstrations(
        task,
        robot.planning_joints,
        dt,
        trajs,
        meta,
        keyframes=kfs,
        parameters=list(vals),
        labels=[f"{spec.parameter}={v:g} {spec.unit}" for v in vals],
    )
