"""Phase-space planning, measured: the dynamic kick, the walk that travels, the velocity
manifold's held-out accuracy.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_phase.py kick --trials 10
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_phase.py walk --trials 10
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_phase.py heldout --task kick
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_phase.py quasi --trials 10

It runs under ``mrrt``'s numerics (:mod:`torchmanifold.numerics`, pinned unless
``MRRT_NUMERICS=native``), as the test suite does. Each prints one table and writes its records
as JSON (``--out``). ``kick``: cRRT-state and
mRRT-state toward the kick's last demonstrated configuration (within one step, at rest on the
right foot after a hold), success / executes (the path replayed as one continuous simulation
reproduces every vertex state bit for bit and its end holds) / motion duration against the
demonstration's. ``quasi``: the quasi-static cRRT and mRRT on the same task (their records as
Table 1 makes them, executed with the default timing), their executed durations, and whether
the same paths execute when timed to the demonstration's duration. ``walk``: the walk's goal as
a world placement of both soles (where the demonstration, played in physics, puts them),
distance travelled and per-foot error (at the path's last vertex: the reached placement, or
for a trial that did not reach it the vertex its goal rated best).
"""

from __future__ import annotations

if __name__ == "__main__":  # mrrt's numerics (pinned), before torch, NumPy or MuJoCo load
    from torchmanifold import numerics

    numerics.apply()

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


def _table(rows, cols):
    w = [max(len(c), *(len(f"{r[c]}") for r in rows)) for c in cols]
    print("  ".join(c.ljust(k) for c, k in zip(cols, w, strict=True)))
    for r in rows:
        print("  ".join(f"{r[c]}".ljust(k) for c, k in zip(cols, w, strict=True)))


def _summary(recs, duration):
    ok = [r for r in recs if r["success"]]
    dur = [r["motion_duration_s"] for r in ok if r["motion_duration_s"] is not None]
    return {
        "success": f"{len(ok)}/{len(recs)}",
        "executes": f"{sum(bool(r['executes']) for r in recs)}/{len(recs)}",
        "duration_s": f"{np.mean(dur):.3f}" if dur else "-",
        "max_ratio": f"{max(dur) / duration:.2f}" if dur else "-",
        "samples": f"{np.mean([r['n_samples'] for r in recs]):.1f}",
        "plan_s": f"{np.mean([r['planning_time_s'] for r in recs]):.2f}",
    }


def kick_or_walk(args) -> dict:
    from robots.experiments import phase
    from robots.khr2hv import load
    from robots.khr2hv.stateful import stateful_evaluator

    robot = load()
    rollout = stateful_evaluator(robot)
    setup = phase.prepare_phase_task(args.task, args.cache, robot, rollout.segment_time)
    if args.walk:
        feet = phase.demonstration_placement(robot, args.task)
        goal = phase.world_goal(setup, rollout, robot, tolerance=args.foot_tolerance)
        start = feet["start"]
    else:
        goal = phase.configuration_goal(setup, rollout)
    print(f"task {setup.task}: demonstration {setup.duration:.3f} s, tau {setup.tau:.4f} s, "
          f"step {setup.step_size:.4f} rad, phase step {setup.phase_step:.4f}, segment "
          f"{rollout.segment_time:.3f} s")  # fmt: skip
    recs, models = [], {}
    for name in args.planners:
        for seed in range(args.trials):
            p = phase.state_planner(name, setup, rollout, goal, seed,
                                    max_iterations=args.iterations, models=models,
                                    world=args.walk)  # fmt: skip
            rec = phase.run_state_trial(p, rollout)
            res = rec.pop("_result")
            if args.walk:  # at the path's last vertex: the goal, or the best vertex found
                end = rollout.sites(res.states[-1])
                err = goal.errors(res.states[-1])
                rec["foot_error_mm"] = {str(s): 1e3 * e for s, e in err.items()}
                rec["travel_mm"] = {str(s): 1e3 * float(end[s][0] - start[s][0]) for s in err}
            recs.append(rec)
            print(f"  {name} seed {seed}: success {rec['success']} executes {rec['executes']} "
                  f"duration {rec['motion_duration_s']} samples {rec['n_samples']} "
                  f"{rec['planning_time_s']:.1f} s {rec.get('foot_error_mm', '')} "
                  f"{rec['goal_reason']}", flush=True)  # fmt: skip
    rows = [{"planner": n, **_summary([r for r in recs if r["planner"] == n], setup.duration)}
            for n in args.planners]  # fmt: skip
    _table(rows, ["planner", "success", "executes", "duration_s", "max_ratio", "samples",
                  "plan_s"])  # fmt: skip
    return {"setup": {"task": setup.task, "duration": setup.duration, "tau": setup.tau,
                      "step_size": setup.step_size, "phase_step": setup.phase_step},
            "records": recs, "summary": rows}  # fmt: skip


def quasi(args) -> dict:
    from robots.experiments.trial import prepare_task, run_trial
    from robots.khr2hv import load
    from robots.sim import ExecutionConfig, RolloutConfig, RolloutEvaluator, time_path
    from robots.sim.execution import execute_trajectory

    robot = load()
    ev = RolloutEvaluator(robot, RolloutConfig(nthread=1))
    setup = prepare_task(args.task, args.cache, robot=robot)
    demo = (
        len(
            np.asarray(
                __import__("robots.demonstrations", fromlist=["as_task"])
                .as_task(args.task)
                .demonstrations.trajectories[0]
            )
        )
        - 1
    ) * 0.005
    recs = []
    for name in args.planners:
        for seed in range(args.trials):
            rec = run_trial(setup, name, seed, robot=robot, evaluator=ev,
                            execution=ExecutionConfig())  # fmt: skip
            dur = fast = None
            if rec["success"]:
                path = np.asarray(rec["path"])
                tt = time_path(robot, path, ExecutionConfig(compensate=False))
                dur = float(tt.vertex_times[-1])
                # the same path at the demonstration's speed: every segment scaled alike
                scale = min(1.0, demo / dur)
                fast_cfg = ExecutionConfig(compensate=False, min_segment_time=0.05 * scale,
                                           speed_fraction=min(1.0, 0.5 / scale))  # fmt: skip
                tf = time_path(robot, path, fast_cfg)
                fr = execute_trajectory(robot, tf, ev, None, setup.stance, setup.end_support)
                fast = {"duration_s": float(tf.vertex_times[-1]), "executes": bool(fr.valid),
                        "reason": fr.reason}  # fmt: skip
            rec.update(motion_duration_s=dur, at_demo_speed=fast)
            recs.append(rec)
            print(f"  {name} seed {seed}: success {rec['success']} executes "
                  f"{rec.get('executable')} duration {dur} fast {fast} samples "
                  f"{rec['n_samples']} {rec['planning_time_s']:.1f} s", flush=True)  # fmt: skip
    ev.close()
    rows = []
    for n in args.planners:
        rs = [r for r in recs if r["planner"] == n]
        ok = [r for r in rs if r["success"]]
        fast = [r["at_demo_speed"] for r in ok]
        rows.append(
            {
                "planner": n,
                "success": f"{len(ok)}/{len(rs)}",
                "executes": f"{sum(bool(r.get('executable')) for r in rs)}/{len(rs)}",
                "duration_s": f"{np.mean([r['motion_duration_s'] for r in ok]):.3f}" if ok else "-",
                "at_demo_speed": f"{sum(f['executes'] for f in fast)}/{len(rs)}",
                "samples": f"{np.mean([r['n_samples'] for r in rs]):.1f}",
                "plan_s": f"{np.mean([r['planning_time_s'] for r in rs]):.2f}",
            }
        )
    _table(rows, ["planner", "success", "executes", "duration_s", "at_demo_speed", "samples",
                  "plan_s"])  # fmt: skip
    return {"demo_duration": demo, "records": recs, "summary": rows}


def heldout(args) -> dict:
    from robots.experiments.phase import heldout_accuracy
    from robots.khr2hv import load

    out = heldout_accuracy(args.task, load(), stride=args.stride)
    print(json.dumps(out, indent=1))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("kick", "walk", "quasi", "heldout"))
    ap.add_argument("--task", default=None, help="task (default: kick, or walk for 'walk')")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--iterations", type=int, default=1500)
    ap.add_argument("--planners", nargs="+", default=None)
    ap.add_argument("--cache", default=None, help="model cache folder (default: a temporary one)")
    ap.add_argument("--foot-tolerance", type=float, default=0.01, help="[m] (walk)")
    ap.add_argument("--stride", type=int, default=1, help="held-out samples: every n-th (heldout)")
    ap.add_argument("--out", default=None, help="write the records as JSON here")
    args = ap.parse_args(argv)
    if args.trials < 1 or args.iterations < 1 or args.stride < 1:
        ap.error("--trials, --iterations and --stride must be >= 1")
    torch.set_num_threads(1)
    args.walk = args.what == "walk"
    args.task = args.task or ("walk" if args.walk else "kick")
    if args.planners is None:
        args.planners = ["cRRT", "mRRT"] if args.what == "quasi" else ["cRRT-state", "mRRT-state"]
    tmp = None
    if args.cache is None:
        tmp = tempfile.TemporaryDirectory()
        args.cache = tmp.name
    t0 = time.perf_counter()
    try:
        fn = {"kick": kick_or_walk, "walk": kick_or_walk, "quasi": quasi, "heldout": heldout}
        out = fn[args.what](args)
    finally:
        if tmp is not None:
            tmp.cleanup()
    print(f"total {time.perf_counter() - t0:.1f} s")
    if args.out:
        Path(args.out).write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
