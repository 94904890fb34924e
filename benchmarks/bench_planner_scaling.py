"""Planner overhead per iteration against tree size, 100 to 20k vertices, for every planner.

Each planner grows one tree (two for the Connect planners) on the kick manifold's box
(``tests/data/mrrt_kick_model.safetensors``, start and goal from its anchors), with goal bias
0 and a goal tolerance so small that no single-tree run stops. The evaluator is cheap and
always valid for the single-tree planners; for the Connect planners it refuses every edge that
crosses a thin slab between start and goal (one comparison), so that the trees cannot join and
grow to full size. A termination condition stamps the process's CPU clock (other processes'
load does not count) before every iteration; the cost
per iteration at tree size N is the median of the iterations that ran while the tree(s) held
N +- 5 % vertices (both trees together for Connect), less the evaluator's time. The
nearest-vertex indices run in the same process, one after the other per planner: "auto" (the
default: the KD-tree in front of mRRT's snakes, the compiled linear screen for cRRT), "kdtree"
and "linear" (the reference). Each row is run ``--reps`` times, the rows taking turns, and
the median of its runs is printed (the machine's load drifts over a run: one run's 1k window
lasts a fraction of a second).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_planner_scaling.py [--max-size 20000]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import torch

import torchmanifold
from planners import (
    RRT,
    ManifoldRRT,
    ManifoldRRTConfig,
    ManifoldRRTConnect,
    PlanningProblem,
    PlanStatus,
    RRTConfig,
    RRTConnect,
    Termination,
)
from planners.evaluation import EvaluationResult

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "tests" / "data" / "mrrt_kick_model.safetensors"
SIZES = (100, 1000, 5000, 20000)


class Stamps(Termination):
    """Stops at ``n`` vertices; stamps the clock, the sample count and the tree size before
    each iteration."""

    def __init__(self, n: int) -> None:
        self.n, self.t, self.samples, self.size = n, [], [], []

    def check(self, progress):
        self.t.append(time.process_time())
        self.samples.append(progress.n_samples)
        self.size.append(progress.tree_size)
        return PlanStatus.SAMPLE_LIMIT if progress.tree_size >= self.n else None


class CheapEvaluator:
    """Valid everywhere, or (``wall`` given) nowhere across the plane ``x . normal = wall``."""

    def __init__(self, normal: np.ndarray | None = None, wall: float = 0.0) -> None:
        self.normal = None if normal is None else torch.from_numpy(normal)
        self.wall = wall
        self.seconds = 0.0

    def evaluate(self, q_from, q_to):
        t0 = time.process_time()
        ok = torch.ones(len(q_from), dtype=torch.bool)
        if self.normal is not None:
            a, b = q_from @ self.normal - self.wall, q_to @ self.normal - self.wall
            ok = (a * b) > 0
        res = EvaluationResult(ok, ["ok" if v else "wall" for v in ok.tolist()])
        self.seconds += time.process_time() - t0
        return res


def kick_problem(model):
    anchors = model.anchors.detach().numpy()
    lo, hi = anchors.min(0), anchors.max(0)
    pad = np.maximum(0.5 * (hi - lo), 0.1)
    start, goal = anchors[0], anchors[len(anchors) // 2]
    t = lambda v: torch.as_tensor(v, dtype=torch.float64)  # noqa: E731
    return PlanningProblem(t(start), t(goal), t(lo - pad), t(hi + pad), 1e-9), start, goal


def grow(name: str, model, index: str, max_size: int, dx: float):
    """Per-iteration costs [s] (per stamp) and tree size at each stamp, for one run."""
    problem, start, goal = kick_problem(model)
    connect = name.endswith("Connect")
    if connect:
        normal = (goal - start) / np.linalg.norm(goal - start)
        ev = CheapEvaluator(normal, float(normal @ (start + goal) / 2))
    else:
        ev = CheapEvaluator()
    common = dict(step_size=dx, goal_bias=0.0, max_iterations=10**7, nearest_index=index)
    if name.startswith("cRRT"):
        cfg = RRTConfig(norm=2, **common)
        planner = (RRTConnect if connect else RRT)(problem, ev, cfg)
    else:
        cfg = ManifoldRRTConfig(manifold_tolerance=1.0, **common)
        planner = (ManifoldRRTConnect if connect else ManifoldRRT)(problem, ev, model, cfg)
    stamps = Stamps(max_size)
    res = planner.solve(termination=stamps)
    assert not res.success, f"{name} joined its trees; the scaling run needs them apart"
    t = np.diff(np.asarray(stamps.t))
    per_eval = ev.seconds / max(1, res.metrics.n_samples)
    return t, np.asarray(stamps.samples), np.asarray(stamps.size[:-1]), per_eval


def at_size(t, samples, size, n, per_eval, mean=False):
    """Median (or, with ``mean``, mean) seconds per iteration, less the evaluator's share,
    while the tree(s) held n +- 5 % vertices."""
    sel = np.flatnonzero((size >= 0.95 * n) & (size <= 1.05 * n))
    if len(sel) == 0:
        return float("nan")
    evals = (samples[sel[-1] + 1] - samples[sel[0]]) / len(sel)  # per iteration in the window
    typical = float(np.mean(t[sel])) if mean else statistics.median(t[sel])
    return typical - evals * per_eval


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-size", type=int, default=20000)
    ap.add_argument(
        "--planners", nargs="+", default=["cRRT", "mRRT", "cRRT-Connect", "mRRT-Connect"]
    )
    ap.add_argument("--indices", nargs="+", default=["auto", "kdtree", "linear"])
    ap.add_argument("--reps", type=int, default=5, help="runs per row (the median is printed)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    model = torchmanifold.load(MODEL)
    dx = 0.0617  # the kick task's step (performance.md)
    sizes = [s for s in SIZES if s <= args.max_size]
    # compile / load the kernels outside the timing
    for name in args.planners:
        for index in args.indices:
            grow(name, model, index, 300, dx)
    print("CPU ms per iteration (overhead, evaluator time removed) at tree size (vertices)")
    print(f"(median over {args.reps} runs, the runs of all rows interleaved)")
    print("planner       index   " + "".join(f"{s:>9d}" for s in sizes) + "  last/1k", flush=True)
    rows = {(name, index): [] for name in args.planners for index in args.indices}
    means = {key: [] for key in rows}
    for _ in range(args.reps):  # one run of every row per round: load drifts hit all rows
        for name, index in rows:
            t, samples, size, per_eval = grow(name, model, index, int(sizes[-1] * 1.06) + 10, dx)
            rows[name, index].append([at_size(t, samples, size, s, per_eval) for s in sizes])
            means[name, index].append(
                [at_size(t, samples, size, s, per_eval, mean=True) for s in sizes]
            )
    spread = []
    for (name, index), runs in rows.items():
        row = np.median(np.asarray(runs), axis=0)
        ratio = row[-1] / row[1] if len(row) > 1 and row[1] > 0 else float("nan")
        cells = "".join(f"{1e3 * v:9.3f}" for v in row)
        print(f"{name:13s} {index:7s} {cells}   {ratio:6.2f}", flush=True)
        if len(sizes) > 1:
            per_run = [r[-1] / r[1] for r in runs]
            mean_run = [r[-1] / r[1] for r in means[name, index]]
            spread.append(
                f"{name} {index}: last/1k per run median {statistics.median(per_run):.2f} "
                f"({min(per_run):.2f}-{max(per_run):.2f}); of the windows' means (every "
                f"iteration, re-indexing included) {statistics.median(mean_run):.2f} "
                f"({min(mean_run):.2f}-{max(mean_run):.2f})"
            )
    print("\n".join(spread))
    print("target: 20k/1k <= 1.5 for cRRT and mRRT with the default index (auto)")


if __name__ == "__main__":
    main()
