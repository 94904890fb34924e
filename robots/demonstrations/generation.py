"""Generate each task's demonstrations: the original and seeded, evaluator-checked perturbations."""

from __future__ import annotations

import numpy as np

from ..exceptions import RobotError
from ..sim import Robot, RolloutEvaluator
from .data import Demonstrations, keyframe_to_json
from .record import check, perturb, play
from .tasks import MOTIONS, MotionSpec

SIGMA = 0.005  # [m] standard deviation of the noise on every sole keyframe offset
N_PERTURBED = 2
MAX_TRIES = 50


def generate(
    robot: Robot,
    task: MotionSpec,
    seed: int = 0,
    sigma: float = SIGMA,
    n_perturbed: int = N_PERTURBED,
    evaluator: RolloutEvaluator | None = None,
) -> Demonstrations:
    """Record a task's original motion and ``n_perturbed`` perturbed instances.

    A perturbed instance adds N(0, sigma^2) to every sole offset of every keyframe but the
    standing one, is played through the servos, and is kept only if the evaluator passes every
    consecutive transition and the motion ends in the task's support phase.

    Raises:
        RobotError: the original fails its own check, or too few perturbations pass in
            ``MAX_TRIES`` tries.
    """
    ev = evaluator or RolloutEvaluator(robot)
    original = play(robot, task)
    verdict = check(ev, original)
    if not (verdict.valid and verdict.end_support == task.end_support):
        raise RobotError(
            f"the original {task.name} demonstration fails its check: {verdict.end_support}"
        )
    rng = np.random.default_rng(seed)
    kept, kept_kf, rejected, tries = [original], [task.keyframes], [], 0
    while len(kept) < 1 + n_perturbed:
        if tries >= MAX_TRIES:
            raise RobotError(
                f"only {len(kept) - 1} of {n_perturbed} perturbed {task.name} instances passed"
            )
        tries += 1
        kf = perturb(task, rng, sigma)
        try:
            traj = play(robot, task, kf)
        except RobotError as e:  # a perturbed keyframe out of the legs' reach is a rejection
            rejected.append(f"try {tries}: {type(e).__name__}")
            continue
        v = check(ev, traj)
        if v.valid and v.end_support == task.end_support:
            kept.append(traj)
            kept_kf.append(kf)
        else:
            bad = sorted({r for r in v.reasons if r != "ok"})
            rejected.append(f"try {tries}: end support {v.end_support}, invalid: {bad}")
    meta = {
        "seed": seed,
        "sigma_m": sigma,
        "perturbation": "N(0, sigma^2) on every sole offset of every keyframe but the first",
        "n_perturbed": n_perturbed,
        "max_tries": MAX_TRIES,
        "tries": tries,
        "rejected": rejected,
        "end_support": task.end_support,
        "paper_length": task.paper_length,
        "description": task.description,
        "motion": task.name,
        "duration_s": task.duration,
        "keyframes": [keyframe_to_json(k) for k in task.keyframes],
        "made_by": "python -m robots.demonstrations (robots/demonstrations/generation.py)",
    }
    return Demonstrations(
        task.name,
        robot.planning_joints,
        float(robot.model.opt.timestep),
        kept,
        meta,
        keyframes=kept_kf,
        labels=["original"] + [f"perturbed {i}" for i in range(1, len(kept))],
    )


def generate_all(
    robot: Robot, seed: int = 0, names: list[str] | None = None
) -> dict[str, Demonstrations]:
    """Demonstrations of every shipped motion (`MOTIONS`, or ``names``), seeded with ``seed``."""
    ev = RolloutEvaluator(robot)
    try:
        return {
            name: generate(robot, MOTIONS[name], seed, evaluator=ev) for name in (names or MOTIONS)
        }
    finally:
        ev.close()
