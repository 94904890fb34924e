"""cRRT against OMPL's RRT with the same Python evaluator, and the OMPL planners beside ours.

1. Overhead per iteration, cRRT / OMPL-RRT (issue 22: target <= 1.2). Both planners get the
   same box, step, goal tolerance, goal bias 0.1, weighted Euclidean metric (cRRT norm=2) and
   the same Python evaluator (``RegionEvaluator``, 5 checks per edge); the goal sits inside an
   obstacle shell, so every run does exactly ``--iterations`` iterations. Overhead = (wall time
   - time inside the evaluator) / iterations. The two planners alternate within each seed (in
   one process, OMP_NUM_THREADS=1), each keeps its least overhead of ``--reps`` runs (the
   same tree each time), and the ratio is the median over seeds. Problems: a 2-D
   and a 10-D box, and with ``--arm`` the arm's carry query with the arm's MuJoCo evaluator.
2. ``--table``: success, median samples and median planning time over seeds for cRRT,
   cRRT-Connect and the OMPL planners on a 2-D wall and a 10-D slab with a hole, and on the
   test sphere S^2 in R^10 with mRRT (learned manifold), mRRT-Connect and OMPL's projected
   planners on the true sphere.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_ompl.py [--table] [--arm]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from planners import (  # noqa: E402
    RRT,
    ManifoldRRT,
    ManifoldRRTConfig,
    ManifoldRRTConnect,
    PlanningProblem,
    RegionEvaluator,
    RRTConfig,
    RRTConnect,
)
from planners.ompl import (  # noqa: E402
    AnalyticConstraint,
    OMPLConfig,
    make_planner,
    ompl_available,
    ompl_version,
)


def box_problem(dim: int, tol: float) -> PlanningProblem:
    start, goal = torch.zeros(dim), torch.zeros(dim)
    start[0], goal[0] = -0.8, 0.8
    return PlanningProblem(start, goal, -torch.ones(dim), torch.ones(dim), tolerance=tol)


def shell(goal: torch.Tensor):
    """Blocked: a shell 0.15 < |x - goal| < 0.3 around the goal (unreachable)."""
    return lambda x: ((x - goal).norm(dim=1) > 0.15) & ((x - goal).norm(dim=1) < 0.3)


def slab(h: float):
    """Blocked: the slab |x0| < 0.1 except a square hole of half-width h at (x1, x2) = 0.5."""

    def blocked(x):
        hole = ((x[:, 1] - 0.5).abs() < h) & ((x[:, 2] - 0.5).abs() < h)
        return (x[:, 0].abs() < 0.1) & ~hole

    return blocked


def wall(x):
    return (x[:, 0].abs() < 0.1) & (x[:, 1] < 0.6)


def overhead(result) -> float:
    m = result.metrics
    return (m.wall_time_s - m.evaluator_time_s) / m.iterations


def crrt_run(prob, ev, step, seed, iters):
    cfg = RRTConfig(step_size=step, goal_bias=0.1, max_iterations=iters, norm=2, seed=seed)
    return RRT(prob, ev, cfg).solve()


def ompl_run(name, prob, ev, step, seed, iters, constraint=None):
    cfg = OMPLConfig(step_size=step, goal_bias=0.1, max_iterations=iters, seed=seed)
    return make_planner(name, prob, ev, cfg, constraint=constraint).solve()


def overhead_ratio(label, prob, make_ev, step, iters, seeds, reps) -> None:
    """Per seed, each planner's least overhead over ``reps`` alternating runs (the same tree
    each time: the least is the run the machine's load disturbed least), and their ratio."""
    ratios, ours, theirs = [], [], []
    for seed in seeds:
        best = {"crrt": math.inf, "ompl": math.inf}
        for rep in range(reps):
            order = ("crrt", "ompl") if (seed + rep) % 2 == 0 else ("ompl", "crrt")
            for who in order:
                ev = make_ev()
                if who == "crrt":
                    r = crrt_run(prob, ev, step, seed, iters)
                else:
                    r = ompl_run("ompl-rrt", prob, ev, step, seed, iters)
                assert r.metrics.iterations == iters and not r.success, "the goal is reachable"
                best[who] = min(best[who], overhead(r))
        a, b = best["crrt"], best["ompl"]
        ours.append(a)
        theirs.append(b)
        ratios.append(a / b)
    print(
        f"| {label} | {iters} | {len(seeds)} | {1e3 * statistics.median(ours):.3f} | "
        f"{1e3 * statistics.median(theirs):.3f} | {statistics.median(ratios):.2f} "
        f"({min(ratios):.2f}-{max(ratios):.2f}) |"
    )


def arm_carry():
    """The arm's carry task, first query, in its sampling box, with the arm's evaluator."""
    from robots.arm import load
    from robots.arm.constraints import constraint_for
    from robots.arm.demonstrations import evaluator_for, load_demonstrations
    from robots.arm.tasks import task
    from robots.experiments.trial import sampling_box

    arm, t = load(), task("carry")
    demos = load_demonstrations("carry")
    q = demos.metadata["queries"][0]
    s, g = np.asarray(q["start"], float), np.asarray(q["goal"], float)
    lo, hi = sampling_box([np.asarray(a, float) for a in demos.trajectories], arm, 0.5, 0.1)
    lo, hi = np.minimum(lo, np.minimum(s, g)), np.maximum(hi, np.maximum(s, g))
    prob = PlanningProblem(*(torch.tensor(v) for v in (s, g, lo, hi)), tolerance=0.05)
    return arm, t, prob, (lambda: evaluator_for(arm, t)), constraint_for(arm, t)


class _Unreachable:
    """An evaluator that judges like ``inner`` but refuses every edge into the goal's
    neighbourhood, so that runs last their whole iteration budget."""

    def __init__(self, inner, goal: torch.Tensor, radius: float):
        self.inner, self.goal, self.radius = inner, goal, radius

    def evaluate(self, q_from, q_to):
        res = self.inner.evaluate(q_from, q_to)
        near = (q_to - self.goal).norm(dim=1) < self.radius
        res.valid = res.valid & ~near
        res.reasons = ["near goal" if n else r for r, n in zip(res.reasons, near, strict=True)]
        return res


def section_overhead(args) -> None:
    print("## Overhead per iteration, cRRT (norm 2) / OMPL-RRT, same Python evaluator\n")
    print("| problem | iterations | seeds | cRRT [ms] | OMPL-RRT [ms] | ratio median (range) |")
    print("|---|---|---|---|---|---|")
    seeds = range(args.seeds)
    for dim in (2, 10):
        prob = box_problem(dim, 0.05)
        overhead_ratio(
            f"{dim}-D box, goal in a shell", prob,
            lambda p=prob: RegionEvaluator(shell(p.goal_configuration)),
            0.1 if dim == 2 else 0.2, args.iterations, seeds, args.reps,
        )  # fmt: skip
    if args.arm:
        _, _, prob, make_ev, _ = arm_carry()
        goal = prob.goal_configuration
        overhead_ratio(
            "arm carry (MuJoCo collision evaluator), goal refused", prob,
            lambda: _Unreachable(make_ev(), goal, 0.3), 0.2, args.arm_iterations, seeds, 1,
        )  # fmt: skip
    print()


def sphere_problem():
    """The planner tests' learned sphere: S^2 in R^10, start (1,0,0), goal (0,1,0), a cap of
    25 degrees around (1,1,0)/sqrt(2) blocked."""
    from torchmanifold import LSMLConfig, fit_lsml
    from torchmanifold.datasets import Sphere

    sphere = Sphere(10, seed=3)
    torch.manual_seed(0)
    model, _ = fit_lsml(sphere.sample(600, seed=4), LSMLConfig(n_centres=40))
    emb = sphere.embedding  # (10, 3) orthonormal

    def native(v):
        return sphere.embed(torch.tensor([v], dtype=torch.float64))[0]

    prob = PlanningProblem(native([1.0, 0, 0]), native([0, 1.0, 0]), torch.full((10,), -1.2),
                           torch.full((10,), 1.2), tolerance=0.08)  # fmt: skip
    centre = torch.tensor([1.0, 1.0, 0.0], dtype=torch.float64) / math.sqrt(2)

    def blocked(x):
        y = x @ emb
        return (y @ centre) / y.norm(dim=1).clamp_min(1e-12) > math.cos(math.radians(25))

    e = emb.numpy()
    normal = np.linalg.svd(np.eye(10) - e @ e.T)[0][:, :7]  # (10, 7) the normal space

    def f(q):
        return np.concatenate([[np.linalg.norm(e.T @ q) - 1.0], normal.T @ q])

    def jac(q):
        y = e.T @ q
        return np.vstack([(e @ y / np.linalg.norm(y))[None], normal.T])

    true = AnalyticConstraint(f, 10, 8, jac, tolerance=1e-9, name="S^2 in R^10")
    return prob, model, lambda: RegionEvaluator(blocked), true


def runners(prob, make_ev, step, model, constraint) -> dict:
    """name -> run(seed) for every planner that applies to a problem."""
    crrt = {"step_size": step, "norm": 2, "max_iterations": 5000}
    out = {
        "cRRT": lambda s: RRT(prob, make_ev(), RRTConfig(seed=s, **crrt)).solve(),
        "cRRT-Connect": lambda s: RRTConnect(prob, make_ev(), RRTConfig(seed=s, **crrt)).solve(),
    }
    if model is not None:
        mc = {"step_size": step, "max_iterations": 2000}
        out["mRRT"] = lambda s: ManifoldRRT(
            prob, make_ev(), model, ManifoldRRTConfig(seed=s, **mc)).solve()  # fmt: skip
        out["mRRT-Connect"] = lambda s: ManifoldRRTConnect(
            prob, make_ev(), model, ManifoldRRTConfig(seed=s, **mc)).solve()  # fmt: skip
    for name in ("ompl-rrt", "ompl-rrtconnect", "ompl-kpiece1", "ompl-bkpiece1"):
        out[name] = lambda s, n=name: ompl_run(n, prob, make_ev(), step, s, 5000)
    if constraint is not None:
        for name in ("ompl-projected-rrt", "ompl-projected-rrtconnect"):
            out[name] = lambda s, n=name: ompl_run(n, prob, make_ev(), step, s, 5000, constraint)
    return out


def section_table(args) -> None:
    seeds = range(args.table_seeds)
    print(f"## Planners on the test problems ({len(seeds)} seeds; medians)\n")
    print("| problem | planner | success | samples | invalid | time [s] |")
    print("|---|---|---|---|---|---|")
    probs = [
        ("2-D wall", box_problem(2, 0.05), lambda: RegionEvaluator(wall), 0.1, None, None),
        ("10-D slab, hole 0.15", box_problem(10, 0.1), lambda: RegionEvaluator(slab(0.15)),
         0.2, None, None),
    ]  # fmt: skip
    sp, model, sp_ev, true = sphere_problem()
    probs.append(("S^2 in R^10, cap", sp, sp_ev, 0.1, model, true))
    for label, prob, make_ev, step, model, constraint in probs:
        for run in runners(prob, make_ev, step, model, constraint).values():
            rs = [run(s) for s in seeds]
            ok = sum(r.success for r in rs)
            med = statistics.median
            print(
                f"| {label} | {rs[0].planner} | {ok}/{len(rs)} | "
                f"{med(r.metrics.n_samples for r in rs):.0f} | "
                f"{med(r.metrics.n_invalid for r in rs):.0f} | "
                f"{med(r.metrics.wall_time_s for r in rs):.3f} |"
            )
            sys.stdout.flush()
    print()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--iterations", type=int, default=2000, help="iterations per box run")
    ap.add_argument("--arm-iterations", type=int, default=150, help="iterations per arm run")
    ap.add_argument("--seeds", type=int, default=5, help="seeds of the overhead ratio")
    ap.add_argument("--reps", type=int, default=3, help="alternating runs per seed (least kept)")
    ap.add_argument("--table", action="store_true", help="also print the planner table")
    ap.add_argument("--table-seeds", type=int, default=10, help="seeds of the planner table")
    ap.add_argument("--arm", action="store_true", help="also measure on the arm's carry task")
    args = ap.parse_args(argv)
    if not ompl_available():
        print("bench_ompl: the optional extra [ompl] is not installed; nothing to measure")
        return 0
    print(f"ompl {ompl_version()}, torch threads {torch.get_num_threads()}\n")
    section_overhead(args)
    if args.table:
        section_table(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
