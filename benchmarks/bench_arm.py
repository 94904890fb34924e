"""The arm's first measurement: cRRT and mRRT on the carry and wipe tasks, the paths measured
against each task's true constraint and against the demonstrations' own violation.

    OMP_NUM_THREADS=1 python benchmarks/bench_arm.py                 # 10 seeds, every query
    OMP_NUM_THREADS=1 python benchmarks/bench_arm.py --seeds 2 --queries 0 --json out.json

The issue's target, checked and printed: on both tasks mRRT's largest violation within 3x the
demonstrations' largest while cRRT's is not, and mRRT needing fewer samples than cRRT.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import torch

from robots.arm import load
from robots.arm.experiment import measure, summarise
from robots.arm.tasks import TASKS
from robots.experiments.trial import PlannerSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", default=sorted(TASKS), choices=sorted(TASKS))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--queries", type=int, nargs="*", default=None, help="default: all")
    ap.add_argument("--step-scale", type=float, default=1.0)
    ap.add_argument("--max-iterations", type=int, default=3000)
    ap.add_argument("--cache", type=Path, default=None, help="model cache (default: temporary)")
    ap.add_argument("--json", type=Path, default=None, help="write the records and rows here")
    args = ap.parse_args()
    torch.set_num_threads(1)
    settings = PlannerSettings(step_scale=args.step_scale, max_iterations=args.max_iterations)
    arm = load()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache or Path(tmp)
        records, setups = measure(
            arm, tuple(args.tasks), range(args.seeds), cache,
            None if args.queries is None else tuple(args.queries), settings=settings,
        )  # fmt: skip
    rows = summarise(records, setups)
    print(f"arm: {len(records)} trials in {time.perf_counter() - t0:.0f} s; settings {settings}")
    for k, s in setups.items():
        print(f"  {k}: {s.query!r}, dx = {s.setup.step_size:.4f} rad, "
              f"LSML held-out error {s.setup.training['heldout_error']:.2e}")  # fmt: skip
    head = ("task", "planner", "success", "samples", "invalid", "time [s]", "quantity",
            "demo max", "max", "median max", "mean", "vertex max", "max/demo", "paths <=3x")  # fmt: skip
    print(" | ".join(head))
    for r in rows:
        cells = [r["task"], r["planner"], f"{r['success']:.2f}", f"{r['samples']:.1f}",
                 f"{r['invalid']:.1f}", f"{r['time_s']:.2f}", r["quantity"], f"{r['demo_max']:.4g}"]  # fmt: skip
        if "max" in r:
            cells += [f"{r['max']:.4g}", f"{r['median_max']:.4g}", f"{r['mean']:.4g}",
                      f"{r['vertex_max']:.4g}", f"{r['ratio']:.1f}", f"{r['within_3x']:.2f}"]  # fmt: skip
        print(" | ".join(cells))
        for q in [k[: -len("_max")] for k in r if k.endswith("_max") and not k.endswith("demo_max")
                  and k not in ("max", "median_max", "vertex_max")]:  # fmt: skip
            print(f"    {q}: max {r[q + '_max']:.4g}, mean {r[q + '_mean']:.4g} "
                  f"(demonstrations' max {r[q + '_demo_max']:.4g})")  # fmt: skip
    print("target (issue 21):")
    for name in args.tasks:
        by = {r["planner"]: r for r in rows if r["task"] == name}
        m, c = by.get("mRRT", {}), by.get("cRRT", {})
        if "ratio" not in m or "ratio" not in c:
            print(f"  {name}: a planner found no path; no verdict")
            continue
        print(f"  {name}: mRRT max/demo {m['ratio']:.1f} ({'<=' if m['ratio'] <= 3 else '>'} 3), "
              f"cRRT max/demo {c['ratio']:.0f} ({'>' if c['ratio'] > 3 else '<='} 3), "
              f"samples mRRT {m['samples']:.1f} vs cRRT {c['samples']:.1f} "
              f"({'fewer' if m['samples'] < c['samples'] else 'not fewer'})")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps({"records": records, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
