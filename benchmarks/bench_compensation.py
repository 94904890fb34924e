"""The shipped demonstrations replayed with and without servo sag compensation (the control).

Each demonstration of each shipped task is executed as a planned path would be
(:func:`robots.sim.execute`, every 10th sample a vertex, the default timing) three ways:
``compensate=False`` (the control: bare vertices commanded), the static sag offsets alone
(``landing_iterations=0``) and the default (static offsets plus the landing correction). The target is
where the demonstration's last sample puts the swing sole (kinematics, stance frame); printed
per task: runs that execute start to goal, the median and the largest physical foot error.

    .venv/bin/python benchmarks/bench_compensation.py [--families] [TASK ...]

``--families``: the demonstration families (step, kick, backstep) instead of the shipped files.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from robots.demonstrations import TARGETS, as_task, load_family
from robots.experiments.trial import swing_position, task_stance
from robots.khr2hv import load
from robots.sim import ExecutionConfig, RolloutConfig, RolloutEvaluator, execute


def vertices(demo: np.ndarray, every: int = 10) -> np.ndarray:
    """Every ``every``-th sample of a (T, dim) demonstration, its last sample included."""
    keep = demo[::every]
    return keep if (len(demo) - 1) % every == 0 else np.concatenate([keep, demo[-1:]])


MODES = {
    "off": ExecutionConfig(compensate=False),
    "static": ExecutionConfig(landing_iterations=0),
    "static + landing (default)": ExecutionConfig(),
}


def replay(
    robot, evaluator, task: str, cfg: ExecutionConfig, families: bool = False
) -> list[tuple[bool, float]]:
    """(executes, physical foot error [m]) per demonstration of a task (or of its family)."""
    if families:
        trajs, stance, end = load_family(task).trajectories, "r", TARGETS[task].end_support
    else:
        t = as_task(task)
        trajs, stance, end = t.demonstrations.trajectories, task_stance(t), t.end_support
    out = []
    for demo in trajs:
        demo = np.asarray(demo, dtype=float)
        target = swing_position(robot, demo[-1], stance)
        res = execute(robot, vertices(demo), cfg, evaluator, target=target, stance=stance,
                      end_support=end)  # fmt: skip
        out.append((bool(res.valid), float(res.task_error)))
    return out


def main(tasks: list[str], families: bool = False) -> None:
    robot = load()
    ev = RolloutEvaluator(robot, RolloutConfig(nthread=1))
    print("| task | compensation | executes | median error [mm] | max error [mm] | time [s] |")
    print("|---|---|---|---|---|---|")
    try:
        for task in tasks:
            for mode, cfg in MODES.items():
                t0 = time.perf_counter()
                runs = replay(robot, ev, task, cfg, families)
                err = 1e3 * np.array([e for _, e in runs])
                ok = sum(v for v, _ in runs)
                print(f"| {task} | {mode} | {ok}/{len(runs)} | "
                      f"{np.median(err):.1f} | {err.max():.1f} | "
                      f"{time.perf_counter() - t0:.1f} |")  # fmt: skip
    finally:
        ev.close()


if __name__ == "__main__":
    args = sys.argv[1:]
    fam = "--families" in args
    names = [a for a in args if a != "--families"]
    main(names or (["step", "kick", "backstep"] if fam else ["step", "kick", "backstep", "walk"]),
         fam)  # fmt: skip
