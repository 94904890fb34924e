"""What the pinned numerics cost: training and planning time per trial, pinned against native.

Fresh processes alternate between the two modes (``ROUNDS`` each, torch at 1 thread). Each
trains the kick and step manifolds (``fit_lsml``, the experiment's settings) and runs trials
0-2 of cRRT and mRRT on both, with the rollout evaluator; it reports the training time and the
mean planning time per trial (``planning_time_s``: the JIT compile is not in it). The first
round warms each mode's Numba cache and is not counted.

    .venv/bin/python benchmarks/bench_numerics.py
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile

ROUNDS = 2
CHILD = r"""
import json, sys, tempfile, time
from torchmanifold import numerics
import torch
torch.set_num_threads(1)
from robots.experiments.trial import prepare_task, run_trial
from robots.khr2hv import load
from robots.sim import RolloutEvaluator
robot = load()
ev = RolloutEvaluator(robot)
out = {"mode": numerics.describe()["mode"], "train_s": 0.0, "plan": {}}
for task in ("kick", "step"):
    t0 = time.perf_counter()
    setup = prepare_task(task, tempfile.mkdtemp(), robot=robot)
    out["train_s"] += time.perf_counter() - t0
    for planner in ("cRRT", "mRRT"):
        times = [run_trial(setup, planner, s, robot=robot, evaluator=ev)["planning_time_s"]
                 for s in range(3)]
        out["plan"][f"{task} {planner}"] = sum(times) / len(times)
ev.close()
print(json.dumps(out))
"""


def child(mode: str) -> dict:
    env = {**os.environ, "MRRT_NUMERICS": mode, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "torchmanifold.numerics", sys.executable, "-c", CHILD]
    if mode == "native":
        cmd = [sys.executable, "-c", CHILD]
        for k in ("MKL_CBWR", "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "NUMBA_CPU_NAME",
                  "NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE", "GLIBC_TUNABLES"):  # fmt: skip
            env.pop(k, None)
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True,
                         cwd=tempfile.mkdtemp())  # fmt: skip
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["mode"] == mode, res
    return res


def main() -> None:
    runs: dict[str, list[dict]] = {"pinned": [], "native": []}
    for r in range(ROUNDS + 1):
        for mode in ("native", "pinned"):
            res = child(mode)
            if r:
                runs[mode].append(res)
    print(f"{ROUNDS} rounds, interleaved; torch 1 thread")
    med = {m: statistics.median(x["train_s"] for x in v) for m, v in runs.items()}
    print(f"training kick + step: pinned {med['pinned']:.2f} s, native {med['native']:.2f} s, "
          f"ratio {med['pinned'] / med['native']:.2f}")  # fmt: skip
    for cell in runs["pinned"][0]["plan"]:
        p = statistics.median(x["plan"][cell] for x in runs["pinned"])
        n = statistics.median(x["plan"][cell] for x in runs["native"])
        print(f"planning per trial, {cell}: pinned {p:.3f} s, native {n:.3f} s, ratio {p / n:.2f}")


if __name__ == "__main__":
    main()
