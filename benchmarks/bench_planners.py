"""Planner overhead per iteration with a free evaluator, at tree sizes 100 and 1,000.

Same seed, same tree: a run of n iterations is a prefix of a longer run, so the cost per
iteration around tree size n is (time(n + 50) - time(n - 50)) / 100. The goal tolerance is set
so small, and the goal bias 0, that no run stops early. If the robots package is importable,
one 0.25 s MuJoCo expansion of the humanoid is timed in the same run for the comparison the
issue asks for.

cRRT's loop overhead on the kick problem (issue 12, item 3): the box of the kick task's
demonstrations (widened as the experiment widens it), dx = 0.0617, the experiment's norm 2, a
trivial evaluator and 3,000 iterations; overhead = (wall time - evaluator time) / iterations,
the median of 5 seeds, printed against the 0.25 ms target.

    .venv/bin/python benchmarks/bench_planners.py
"""

from __future__ import annotations

import time

import numpy as np
import torch

from planners import RRT, FreeEvaluator, ManifoldRRT, ManifoldRRTConfig, PlanningProblem, RRTConfig
from torchmanifold import fit_lsml
from torchmanifold.datasets import Sphere


def run_time(make, n: int) -> float:
    planner = make(n)
    t0 = time.perf_counter()
    res = planner.solve()
    dt = time.perf_counter() - t0
    assert res.metrics.iterations == n
    return dt


def per_iteration(make, size: int, half: int = 50) -> float:
    return (run_time(make, size + half) - run_time(make, size - half)) / (2 * half)


def mujoco_expansion_times() -> dict[str, float] | None:
    """Seconds per expansion of the humanoid: the default evaluator (0.25 s of motion and
    0.25 s of settling) and a bare 0.25 s rollout."""
    try:
        from robots import RolloutConfig, RolloutEvaluator, load
    except ImportError:
        return None
    robot = load()
    q0 = robot.stand[None]
    q1 = q0 + 0.02
    out = {}
    for label, cfg in (
        ("default expansion (0.25 s motion + 0.25 s settle)", RolloutConfig(nthread=1)),
        ("bare 0.25 s expansion", RolloutConfig(nthread=1, settle_time=0.005)),
    ):
        ev = RolloutEvaluator(robot, cfg)
        ev.evaluate(q0, q1)
        t0 = time.perf_counter()
        for _ in range(50):
            ev.evaluate(q0, q1)
        out[label] = (time.perf_counter() - t0) / 50
        ev.close()
    return out


CRRT_TARGET_MS = 0.25


def kick_box() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, str]:
    """Start, goal and box of the kick task (a 10-D box of its size if robots is missing)."""
    try:
        from robots.demonstrations import load as load_demos
    except ImportError:
        hi = torch.full((10,), 0.8, dtype=torch.float64)
        return -0.5 * hi, 0.5 * hi, -hi, hi, "a 10-D box of kick's size"
    d = load_demos("kick")
    q = torch.tensor(np.concatenate(d.trajectories))
    lo, hi = q.min(0).values, q.max(0).values
    pad = torch.clamp(0.1 * (hi - lo), min=0.05)  # the experiment's bound_margin and floor
    start, goal = torch.tensor(d.start), torch.tensor(d.goal)
    return start, goal, lo - pad, hi + pad, "the kick task's box"


def crrt_overhead(n_iterations: int = 3000, seeds=range(5)) -> tuple[float, str]:
    """Median cRRT overhead per iteration [s] on the kick problem with a trivial evaluator."""
    start, goal, lower, upper, label = kick_box()
    problem = PlanningProblem(start, goal, lower, upper, 1e-9)
    out = []
    for seed in seeds:
        cfg = RRTConfig(
            step_size=0.0617, goal_bias=0.0, max_iterations=n_iterations, norm=2, seed=seed
        )
        m = RRT(problem, FreeEvaluator(), cfg).solve().metrics
        out.append((m.wall_time_s - m.evaluator_time_s) / m.iterations)
    return float(np.median(out)), label


def main() -> None:
    torch.manual_seed(0)
    ds = Sphere(10, seed=0)
    model, _ = fit_lsml(ds.sample(800, seed=1))
    u = torch.tensor([[1.0, 0, 0], [0, 1.0, 0]], dtype=torch.float64)
    start, goal = ds.embed(u)
    problem = PlanningProblem(start, goal, torch.full((10,), -1.2), torch.full((10,), 1.2), 1e-9)
    ev = FreeEvaluator()

    def crrt(n):
        return RRT(problem, ev, RRTConfig(step_size=0.1, goal_bias=0.0, max_iterations=n, seed=0))

    def mrrt(n):
        return ManifoldRRT(
            problem,
            ev,
            model,
            ManifoldRRTConfig(
                step_size=0.1, goal_bias=0.0, max_iterations=n, seed=0, manifold_tolerance=0.01
            ),
        )

    print(
        f"torch {torch.__version__}, threads {torch.get_num_threads()}; free evaluator; D=10 sphere"
    )
    print("| tree size | cRRT [ms/iteration] | mRRT [ms/iteration] | mRRT / cRRT |")
    print("|---|---|---|---|")
    figures = {}
    for size in (100, 1000):
        c, m = per_iteration(crrt, size), per_iteration(mrrt, size)
        figures[size] = m
        print(f"| {size} | {c * 1e3:.3f} | {m * 1e3:.2f} | {m / c:.0f} |")
    oh, label = crrt_overhead()
    verdict = "meets" if oh * 1e3 <= CRRT_TARGET_MS else "misses"
    print(
        f"cRRT loop overhead on {label}, trivial evaluator, 3,000 iterations, norm 2: "
        f"{oh * 1e3:.3f} ms/iteration; target <= {CRRT_TARGET_MS} ms: {verdict} it"
    )
    times = mujoco_expansion_times()
    if times is None:
        print("robots not importable: no MuJoCo expansion timed")
        return
    for label, t in times.items():
        print(
            f"one MuJoCo {label}, B=1: {t * 1e3:.2f} ms; mRRT overhead at 1,000 vertices / it: "
            f"{figures[1000] / t:.1f} (target < 1)"
        )


if __name__ == "__main__":
    main()
