"""Planner overhead per iteration: cRRT against OMPL's RRT, and mRRT against one expansion.

1. cRRT against OMPL's RRT (``pip install ompl``; skipped with the reason where ``import ompl``
   fails). Both plan in the kick task's box (10-D; its demonstrations' start and goal when
   ``robots`` is importable, else the kick model's anchors) with the same step, goal bias 0 (a goal-biased run lands on the goal),
   the Euclidean metric (cRRT ``norm=2``; OMPL's RealVectorStateSpace) and a goal tolerance so
   small that no run stops, for the same number of iterations. Both call the same Python
   evaluator (always valid, its time measured inside it): OMPL through a MotionValidator that
   hands it the two states as (1, D) tensors, as an adapter must. Overhead = (wall time -
   evaluator time) / iterations, in the process's CPU time (other processes' load does not
   count); seeds interleaved, medians printed with their ratio.
2. mRRT (and mRRT-Connect) on whole kick runs, as Table 1 plans them (the shipped
   demonstrations, the default LSML, a MuJoCo ``RolloutEvaluator`` with nthread 1): overhead
   per iteration against the evaluator time per expansion of the same runs. Needs ``robots``.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_planner_overhead.py [--seeds 5]
        [--skip-ompl] [--skip-kick] [--split]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from planners import RRT, EvaluationResult, PlanningProblem, RRTConfig

ROOT = Path(__file__).resolve().parents[1]
DX = 0.0617  # the kick task's step (performance.md)


class TimedFree:
    """Always valid; accumulates the time spent inside :meth:`evaluate` [s]."""

    def __init__(self) -> None:
        self.seconds, self.calls = 0.0, 0

    def evaluate(self, q_from, q_to):
        t0 = time.process_time()
        n = len(q_from)
        res = EvaluationResult(torch.ones(n, dtype=torch.bool), ["ok"] * n)
        self.calls += n
        self.seconds += time.process_time() - t0
        return res


def kick_box():
    """(start, goal, lower, upper) float64 arrays of the kick task (or of its model)."""
    try:
        from robots.demonstrations import load as load_demos

        d = load_demos("kick")
        q = np.concatenate(d.trajectories)
        start, goal = np.asarray(d.start, float), np.asarray(d.goal, float)
    except ImportError:
        import torchmanifold

        m = torchmanifold.load(ROOT / "tests" / "data" / "mrrt_kick_model.safetensors")
        q = m.anchors.detach().numpy()
        start, goal = q[0], q[len(q) // 2]
    lo, hi = q.min(0), q.max(0)
    pad = np.maximum(0.5 * (hi - lo), 0.1)
    return start, goal, lo - pad, hi + pad


def crrt_overhead(box, iterations: int, seed: int) -> float:
    start, goal, lo, hi = (torch.from_numpy(np.asarray(v, float)) for v in box)
    ev = TimedFree()
    problem = PlanningProblem(start, goal, lo, hi, 1e-12)
    cfg = RRTConfig(step_size=DX, goal_bias=0.0, max_iterations=iterations, norm=2, seed=seed)
    t0 = time.process_time()
    res = RRT(problem, ev, cfg).solve()
    wall = time.process_time() - t0
    assert res.metrics.iterations == iterations
    return (wall - ev.seconds) / iterations


def ompl_overhead(box, iterations: int, seed: int) -> float:
    from ompl import base as ob
    from ompl import geometric as og

    start, goal, lo, hi = box
    dim = len(start)
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    ev = TimedFree()

    class Validator(ob.MotionValidator):
        """Hands each motion to the Python evaluator as (1, D) tensors."""

        def __init__(self, si) -> None:
            super().__init__(si)
            self.n = 0

        def checkMotion(self, s1, s2, *rest):  # noqa: N802  (OMPL's name)
            self.n += 1
            a = torch.tensor([[s1[i] for i in range(dim)]], dtype=torch.float64)
            b = torch.tensor([[s2[i] for i in range(dim)]], dtype=torch.float64)
            return bool(ev.evaluate(a, b).valid[0])

    mv = Validator(si)
    si.setStateValidityChecker(ob.AllValidStateValidityChecker(si))
    si.setMotionValidator(mv)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    s, g = space.allocState(), space.allocState()
    for i in range(dim):
        s[i], g[i] = float(start[i]), float(goal[i])
    pdef.setStartAndGoalStates(s, g, 1e-12)
    planner = og.RRT(si)
    planner.setRange(DX)
    planner.setGoalBias(0.0)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.process_time()
    planner.solve(ob.PlannerTerminationCondition(lambda: mv.n >= iterations))
    wall = time.process_time() - t0
    return (wall - ev.seconds) / max(1, mv.n)


def crrt_against_ompl(seeds: int, iterations: int) -> None:
    try:
        import ompl  # noqa: F401
    except ImportError as e:
        print(f"cRRT vs OMPL RRT: skipped (import ompl failed: {e}; pip install ompl)")
        return
    box = kick_box()
    crrt_overhead(box, 200, 0)  # warm up both
    ompl_overhead(box, 200, 0)
    ours, theirs = [], []
    for seed in range(seeds):
        ours.append(crrt_overhead(box, iterations, seed))
        theirs.append(ompl_overhead(box, iterations, seed))
    a, b = statistics.median(ours), statistics.median(theirs)
    print(
        f"cRRT overhead {1e3 * a:.4f} ms/iteration, OMPL RRT {1e3 * b:.4f} ms/iteration "
        f"({iterations} iterations, {seeds} seeds, medians): ratio {a / b:.2f} (target <= 1.2)"
    )


class SplitTimer:
    """Wraps a space's project, nearest, walk and distance (instance attributes): the seconds
    each took in all, so that a run's overhead can be split into the compiled kernels' share
    and the loop's."""

    PARTS = ("project", "nearest", "walk", "distance")

    def __init__(self, space) -> None:
        self.seconds = dict.fromkeys(self.PARTS, 0.0)
        for name in self.PARTS:
            setattr(space, name, self._timed(name, getattr(space, name)))

    def _timed(self, name, fn):
        def call(*args):
            t0 = time.perf_counter()
            try:
                return fn(*args)
            finally:
                self.seconds[name] += time.perf_counter() - t0

        return call


def mrrt_on_kick(seeds: int, split: bool = False) -> None:
    try:
        import robots  # noqa: F401
    except ImportError as e:
        print(f"mRRT on kick: skipped (robots not importable: {e})")
        return
    from bench_mrrt import kick_planning  # the same kick set-up as the other kick benchmark

    from planners import ManifoldRRT, ManifoldRRTConfig, ManifoldRRTConnect
    from planners.space import lsml_space

    ev, model, problem, dx = kick_planning()
    stats = {"mRRT": [], "mRRT-Connect": []}
    timer = None
    warm = ManifoldRRTConfig(step_size=dx, max_iterations=20, seed=0, manifold_tolerance=0.05)
    for cls in (ManifoldRRT, ManifoldRRTConnect):  # compile (or load) the kernels untimed
        cls(problem, ev, model, warm).solve()
    for seed in range(seeds):
        for name in stats:
            cfg = ManifoldRRTConfig(
                step_size=dx, max_iterations=3000, seed=seed, manifold_tolerance=0.05
            )
            cls = ManifoldRRT if name == "mRRT" else ManifoldRRTConnect
            space = None
            if split and name == "mRRT":
                space = lsml_space(model, cfg.projection, cfg.snake, cfg.backend)
                parts = SplitTimer(space)
                if timer is None:
                    timer = parts
                else:  # one sum over the runs
                    parts.seconds = timer.seconds
            stats[name].append(cls(problem, ev, model, cfg, space=space).solve().metrics)
    for name, ms in stats.items():
        wall = sum(m.wall_time_s for m in ms)
        ev_t = sum(m.evaluator_time_s for m in ms)
        n_iter, n_exp = sum(m.iterations for m in ms), max(1, sum(m.n_samples for m in ms))
        per_iter, per_sample, per_exp = (wall - ev_t) / n_iter, (wall - ev_t) / n_exp, ev_t / n_exp
        print(
            f"{name} on kick, {len(ms)} runs, {n_iter} iterations, {n_exp} expansions: "
            f"{1e3 * per_exp:.3f} ms per expansion; overhead {1e3 * per_iter:.3f} ms per "
            f"iteration (ratio {per_iter / per_exp:.3f}, target <= 0.25 for mRRT), "
            f"{1e3 * per_sample:.3f} ms per expansion (ratio {per_sample / per_exp:.3f}; a "
            "Connect iteration extends many times)"
        )
        if name == "mRRT" and timer is not None:
            overhead = wall - ev_t
            shares = ", ".join(
                f"{k} {100 * v / overhead:.1f} %" for k, v in timer.seconds.items() if v > 0
            )
            rest = overhead - sum(timer.seconds.values())
            print(
                f"  mRRT overhead by part: {shares}, the rest (the loop) {100 * rest / overhead:.1f} %"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--iterations", type=int, default=3000)
    ap.add_argument("--skip-kick", action="store_true", help="only cRRT against OMPL")
    ap.add_argument("--skip-ompl", action="store_true", help="only the kick runs")
    ap.add_argument(
        "--split",
        action="store_true",
        help="also split mRRT's overhead by the space's calls (projection, nearest, walk, "
        "distance) against the loop (their timers add a microsecond a call)",
    )
    args = ap.parse_args()
    torch.set_num_threads(1)
    if not args.skip_ompl:
        crrt_against_ompl(args.seeds, args.iterations)
    if not args.skip_kick:
        mrrt_on_kick(args.seeds, args.split)


if __name__ == "__main__":
    main()
