"""mRRT planner overhead per iteration against one MuJoCo expansion, on recorded kick queries.

Replays every query the planner asked in three recorded kick runs
(``tests/data/mrrt_kick_queries.npz``, see ``tests/data/record_mrrt_queries.py``): the
projection of each random sample, each GEODESIC_D nearest-vertex query and its STEP walk. The
overhead per iteration is the replay time over the runs' iteration count (the goal test's
snakes, under 1 % of the time, are not in the record). It is divided by the time of one
expansion, ``RolloutEvaluator(robots.load(), RolloutConfig(nthread=1)).evaluate`` on a B=1
edge of the kick demonstration, measured in the same process. Target: ratio <= 0.35.

Then plans the kick task end to end, as Table 1 does (the shipped demonstrations, the default
LSML, cRRT with the Euclidean metric, seeds 0-4 interleaved): the planner overhead of a run is
its wall time less its evaluator time, per iteration, against the evaluator time per sample of
the same runs; and the wall time of mRRT against cRRT's.

It also prints how the compiled path's nearest answers agree with the torch path's on the
replayed queries, and the JIT compile time of the compiled path, cold (empty cache directory)
and warm (cached on disk), each in a fresh process. Run it alone, at one thread:

    PYTHONPATH=. OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_mrrt.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

import torchmanifold
from torchmanifold import Projection, ProjectionConfig, Snake, SnakeConfig, walk
from torchmanifold.compiled import CompiledManifold

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
PROJ, SNAKE = ProjectionConfig(max_step=0.25), SnakeConfig(rtol=1e-4)  # ManifoldRRTConfig's

_COMPILE_SNIPPET = """
import time, numpy as np
t0 = time.perf_counter()
import torchmanifold
from torchmanifold.compiled import CompiledManifold
from torchmanifold import ProjectionConfig, SnakeConfig
m = torchmanifold.load({model!r})
t1 = time.perf_counter()
cm = CompiledManifold(m, ProjectionConfig(max_step=0.25), SnakeConfig(rtol=1e-4))
x = m.anchors[0].numpy()
cm.project(x + 0.01); cm.snake(x, m.anchors[5].numpy())
_, _, path = cm.nearest(x, m.anchors[:20].numpy()); cm.walk(path, 0.05)
print(time.perf_counter() - t1)
"""


def compile_seconds(cache_dir: str) -> float:
    """JIT compile (or cache load) time of all compiled kernels, in a fresh process."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, OMP_NUM_THREADS="1")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    code = _COMPILE_SNIPPET.format(model=str(DATA / "mrrt_kick_model.safetensors"))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def replay_compiled(cm: CompiledManifold, qs: dict) -> float:
    """Seconds to answer every recorded query with the compiled path."""
    dx = float(qs["dx"])
    t0 = time.perf_counter()
    for x in qs["project_x"]:
        cm.project(x)
    for q, off, m in zip(qs["nearest_query"], qs["nearest_offset"], qs["nearest_m"], strict=True):
        _, _, path = cm.nearest(q, qs["nodes"][off : off + m])
        cm.walk(path, dx)
    return time.perf_counter() - t0


def replay_torch(model, qs: dict, stride: int = 1) -> tuple[float, dict]:
    """Seconds to answer every ``stride``-th recorded query with the torch path, scaled to all,
    and its nearest-query answers by query index: (vertex, path (T, D), length, step (D,))."""
    proj, snake, dx = Projection(model, PROJ), Snake(model, SNAKE, PROJ), float(qs["dx"])
    px = torch.from_numpy(qs["project_x"][::stride])
    nq = torch.from_numpy(qs["nearest_query"])
    nodes = torch.from_numpy(qs["nodes"])
    answers = {}
    t0 = time.perf_counter()
    for x in px:
        proj(x[None])
    for k in range(0, len(nq), stride):
        off, m = int(qs["nearest_offset"][k]), int(qs["nearest_m"][k])
        res = snake.nearest(nq[k][None], nodes[off : off + m])
        answers[k] = (res.index[0], res.paths[0], res.distance[0], walk(res.paths, dx).points[0])
    return (time.perf_counter() - t0) * stride, answers


def agreement(cm: CompiledManifold, qs: dict, answers: dict, atol: float = 1e-9) -> str:
    """How the compiled path's nearest answers compare with the torch path's (the test,
    tests/torchmanifold/test_compiled.py, also explains the queries outside atol)."""
    same, within, worst = 0, 0, 0.0
    for k, (index, path, length, step) in answers.items():
        off, m = int(qs["nearest_offset"][k]), int(qs["nearest_m"][k])
        i, dist, p = cm.nearest(qs["nearest_query"][k], qs["nodes"][off : off + m])
        ours = np.concatenate([cm.walk(p, float(qs["dx"])), p.ravel(), [dist]])
        ref = np.concatenate([step.numpy(), path.numpy().ravel(), [float(length)]])
        d = float(np.abs(ours - ref).max()) / max(1.0, float(np.abs(ref).max()))  # as the test
        same += i == int(index)
        within += d <= atol
        worst = max(worst, d)
    n = len(answers)
    return (
        f"compiled vs torch on {n} nearest queries: the same vertex on {same}/{n}; path, length "
        f"and next vertex within {atol:g} on {within}/{n} (worst {worst:.2g})"
    )


def expansion_seconds(repeat: int) -> list[float]:
    """Times of B=1 MuJoCo expansions along the kick demonstration."""
    import robots
    from robots.demonstrations import load as load_demos

    ev = robots.RolloutEvaluator(robots.load(), robots.RolloutConfig(nthread=1))
    traj = load_demos("kick").trajectories[0]
    edges = [(traj[i][None], traj[i + 5][None]) for i in range(0, len(traj) - 5, 7)][:repeat]
    ev.evaluate(*edges[0])  # warm up
    ts = []
    for a, b in edges:
        t0 = time.perf_counter()
        ev.evaluate(a, b)
        ts.append(time.perf_counter() - t0)
    return ts


def kick_planning():
    """The kick task's planning set-up as Table 1 builds it: (its evaluator (one thread), its
    LSML model, its PlanningProblem (the demonstrations' box padded by ExperimentConfig's
    bound_margin and bound_floor, the step dx of the model's neighbours), dx)."""
    import robots
    from planners import PlanningProblem, neighbour_step_size
    from robots.demonstrations import load as load_demos

    robot = robots.load()
    ev = robots.RolloutEvaluator(robot, robots.RolloutConfig(nthread=1))
    demos = load_demos("kick")
    trajs = [torch.tensor(t) for t in demos.trajectories]
    model, _ = torchmanifold.fit_lsml(trajs)
    dx = neighbour_step_size(model, trajs)
    allq = np.concatenate(demos.trajectories)
    lo, hi = allq.min(0), allq.max(0)
    pad = np.maximum(0.5 * (hi - lo), 0.1)  # ExperimentConfig's bound_margin, bound_floor
    box = np.maximum(lo - pad, robot.planning_lower), np.minimum(hi + pad, robot.planning_upper)
    t = lambda v: torch.as_tensor(v, dtype=torch.float64)  # noqa: E731
    problem = PlanningProblem(t(demos.start), t(demos.goal), t(box[0]), t(box[1]), dx)
    return ev, model, problem, dx


def end_to_end(seeds: range) -> None:
    """Whole planning runs on the kick task: overhead per iteration and wall time per planner."""
    from planners import RRT, ManifoldRRT, ManifoldRRTConfig, RRTConfig

    ev, model, problem, dx = kick_planning()
    stats = {"cRRT": [], "mRRT": []}
    for seed in seeds:
        for name in stats:
            if name == "cRRT":
                cfg = RRTConfig(step_size=dx, max_iterations=3000, norm=2, seed=seed)
                res = RRT(problem, ev, cfg).solve()
            else:
                cfg = ManifoldRRTConfig(
                    step_size=dx, max_iterations=3000, seed=seed, manifold_tolerance=0.05
                )
                res = ManifoldRRT(problem, ev, model, cfg).solve()
            stats[name].append(res.metrics)
    for name, ms in stats.items():
        wall = sum(m.wall_time_s for m in ms)
        ev_t = sum(m.evaluator_time_s for m in ms)
        per_iter = (wall - ev_t) / sum(m.iterations for m in ms)
        per_exp = ev_t / max(1, sum(m.n_samples for m in ms))
        print(
            f"{name} end to end, {len(ms)} runs: wall {wall:6.2f} s, "
            f"{1e3 * per_iter:6.3f} ms overhead per iteration, "
            f"{1e3 * per_exp:6.3f} ms per expansion, ratio {per_iter / per_exp:6.3f}"
        )
    wall = {k: sum(m.wall_time_s for m in v) for k, v in stats.items()}
    print(f"mRRT / cRRT wall time on kick: {wall['mRRT'] / wall['cRRT']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="torch replay on every 4th query")
    ap.add_argument("--repeat", type=int, default=5, help="replays of the compiled path")
    args = ap.parse_args()
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_seconds(cache)
        warm = compile_seconds(cache)
    print(f"JIT compile, cold (empty NUMBA_CACHE_DIR): {cold:.2f} s; warm (cached): {warm:.2f} s")

    model = torchmanifold.load(DATA / "mrrt_kick_model.safetensors")
    with np.load(DATA / "mrrt_kick_queries.npz", allow_pickle=False) as f:
        qs = dict(f)
    iters = int(qs["iterations"])
    cm = CompiledManifold(model, PROJ, SNAKE)
    replay_compiled(cm, qs)  # compile or load the cache outside the timing
    t_exp = expansion_seconds(30)  # before and after the replays
    # interleave the measurements so that load swings hit both
    t_c = [replay_compiled(cm, qs) for _ in range(args.repeat)]
    t_torch, answers = replay_torch(model, qs, stride=4 if args.quick else 1)
    t_t = [t_torch]
    t_exp += expansion_seconds(30)
    t_c += [replay_compiled(cm, qs) for _ in range(args.repeat)]
    n_p, n_n = len(qs["project_x"]), len(qs["nearest_query"])
    print(f"replayed {n_p} projections and {n_n} nearest+walk queries of {iters} iterations")
    print(
        f"one expansion (B=1, nthread=1): median {1e3 * statistics.median(t_exp):.3f} ms, "
        f"min {1e3 * min(t_exp):.3f} ms"
    )
    for name, t in (("compiled", t_c), ("torch", t_t)):
        for stat, f in (("median", statistics.median), ("min", min)):
            per = f(t) / iters
            print(
                f"{name:8s} ({stat:6s}): {1e3 * per:8.3f} ms overhead per iteration, "
                f"ratio to one expansion {per / f(t_exp):6.3f} (target <= 0.35)"
            )
    t_c, t_t = statistics.median(t_c), statistics.median(t_t)
    print(f"speed-up compiled over torch: {t_t / t_c:.1f}x")
    print(agreement(cm, qs, answers))
    end_to_end(range(2 if args.quick else 5))


if __name__ == "__main__":
    main()
