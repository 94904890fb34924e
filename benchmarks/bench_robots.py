"""Rollout evaluation throughput: a 0.25 s expansion, one at a time and batched, against mj_step.

The evaluator's rollout is 0.25 s of motion (the issue's expansion) with settle_time set as
small as one step here, so that both sides simulate the same 51 steps. The baseline is a bare
Python loop of mj_setState + ctrl + mj_step over the same steps, one sample at a time.

    .venv/bin/python benchmarks/bench_robots.py
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

import robots
from robots.sim import FULL


def main() -> None:
    robot = robots.load()
    cfg = robots.RolloutConfig(motion_time=0.25, settle_time=0.005)
    rng = np.random.default_rng(0)
    n = 256
    qf = robot.stand + rng.uniform(-0.03, 0.03, (n, robot.dim))
    qt = qf + rng.uniform(-0.1, 0.1, (n, robot.dim))
    m = robot.model
    d = mujoco.MjData(m)
    nstep = int(round(0.255 / m.opt.timestep))

    # baseline: bare mj_step over the same steps, from the same placed states
    states = []
    for i in range(n):
        d.qpos[:] = robot.place_on_foot(qf[i]).qpos
        d.qvel[:] = 0
        s = np.empty(mujoco.mj_stateSize(m, FULL))
        mujoco.mj_getState(m, d, s, FULL)
        states.append(s)
    t0 = time.perf_counter()
    for i in range(n):
        mujoco.mj_setState(m, d, states[i], FULL)
        d.ctrl[:] = robot.full(qt[i])
        for _ in range(nstep):
            mujoco.mj_step(m, d)
    t_bare = (time.perf_counter() - t0) / n

    results = {}
    for threads in (1, 2):
        ev = robots.RolloutEvaluator(
            robot, robots.RolloutConfig(**{**cfg.__dict__, "nthread": threads})
        )
        assert ev._nstep == nstep
        t0 = time.perf_counter()
        for i in range(64):
            ev.evaluate(qf[i : i + 1], qt[i : i + 1])
        results[(threads, 1)] = (time.perf_counter() - t0) / 64
        t0 = time.perf_counter()
        for k in range(n // 64):
            ev.evaluate(qf[64 * k : 64 * (k + 1)], qt[64 * k : 64 * (k + 1)])
        results[(threads, 64)] = (time.perf_counter() - t0) / n
        ev.close()

    print(
        f"mujoco {mujoco.__version__}; {nstep} steps of {m.opt.timestep * 1e3:.0f} ms per expansion"
    )
    print("| mode | ms per expansion | expansions/s | ratio to bare mj_step (1 thread) |")
    print("|---|---|---|---|")
    print(f"| bare mj_step loop, one at a time | {t_bare * 1e3:.2f} | {1 / t_bare:,.0f} | 1.00 |")
    for (threads, b), t in results.items():
        label = f"RolloutEvaluator, B={b}, {threads} thread{'s' if threads > 1 else ''}"
        print(f"| {label} | {t * 1e3:.2f} | {1 / t:,.0f} | {t / t_bare:.2f} |")
    over = results[(1, 64)] / t_bare - 1
    print(f"evaluator overhead over bare stepping (B=64, 1 thread): {over:+.0%} (target < +20 %)")
    print(
        f"batched on 2 threads vs bare single-thread stepping: {t_bare / results[(2, 64)]:.2f}x faster"
    )


if __name__ == "__main__":
    main()
