"""Benchmarks of torchmanifold on this machine: training, projection throughput, geodesic NN.

Prints figures and ratios against baselines measured in the same run. Run it alone (two
2-thread jobs at once slow each other 10-100x on a 2-core machine):

    .venv/bin/python benchmarks/bench_torchmanifold.py
"""

from __future__ import annotations

import statistics
import time

import torch

from torchmanifold import LSMLConfig, Projection, Snake, fit_lsml
from torchmanifold.compiled import CompiledManifold
from torchmanifold.datasets import SwissRoll
from torchmanifold.evaluation import normal_offsets


def timed(fn, repeat=5):
    out, ts = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return out, statistics.median(ts)


def trajectories(ds: SwissRoll, n_traj=3, n=300):
    """Three roll-wise trajectories at heights 4.5, 5.0, 5.5: (n, D) each."""
    t = torch.linspace(ds.t_min + 0.5, ds.t_max - 0.5, n, dtype=torch.float64)
    return [
        ds.points(torch.stack([t, torch.full_like(t, 4.5 + 0.5 * i)], 1)) for i in range(n_traj)
    ]


def strip_points(ds: SwissRoll, n: int, gen: torch.Generator) -> torch.Tensor:
    """n points of the strip the trajectories cover (t inside, heights 4.5 to 5.5)."""
    t = (
        ds.t_min
        + 0.5
        + (ds.t_max - ds.t_min - 1) * torch.rand(n, generator=gen, dtype=torch.float64)
    )
    h = 4.5 + torch.rand(n, generator=gen, dtype=torch.float64)
    return ds.points(torch.stack([t, h], 1))


def main() -> None:
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    ds = SwissRoll(10, seed=0)
    trajs = trajectories(ds)

    (model, rep), t_adam = timed(lambda: fit_lsml(trajs), repeat=3)
    _, t_ridge = timed(lambda: fit_lsml(trajs, LSMLConfig(theta_solver="ridge")), repeat=3)
    print("\n## Training: 3 trajectories x 300 points, D=10, d=2, default restarts (R=4)")
    print(f"adam (default): {t_adam:.2f} s  (target < 5 s)")
    print(f"ridge (closed form): {t_ridge:.2f} s  ratio adam/ridge = {t_adam / t_ridge:.2f}")
    print(
        f"pairs {rep.n_pairs} (cross-trajectory {rep.n_cross_pairs}), held-out error {rep.heldout_error:.2e}"
    )

    gen = torch.Generator().manual_seed(5)
    x = normal_offsets(ds, strip_points(ds, 10_000, gen), 0.05, seed=6)
    proj = Projection(model)
    res, t_proj = timed(lambda: proj(x), repeat=3)
    _, t_feat = timed(lambda: model._basis(x), repeat=5)
    print("\n## Projection, B = 10,000 points of the trained strip pushed 0.05 off the roll")
    print(f"throughput: {len(x) / t_proj:,.0f} points/s  (target > 20,000)")
    print(
        f"median iterations {int(res.iterations.median())}, converged {res.converged.double().mean():.3f}, "
        f"distance to the true roll p95 {ds.distance(res.points).quantile(0.95):.2e}"
    )
    print(
        f"one orthonormal tangent evaluation of the batch: {t_feat * 1e3:.1f} ms "
        f"(projection = {t_proj / t_feat:.1f} evaluations)"
    )
    far = normal_offsets(ds, ds.sample(10_000, seed=8), 0.05, seed=9)
    res_far, t_far = timed(lambda: proj(far), repeat=1)
    print(
        f"points over the whole roll, mostly far outside the trained strip: {len(far) / t_far:,.0f} points/s, "
        f"converged {res_far.converged.double().mean():.3f} (the iteration cap bounds the cost)"
    )

    gen = torch.Generator().manual_seed(7)
    nodes, queries = strip_points(ds, 1000, gen), strip_points(ds, 50, gen)
    snake = Snake(model)
    _, t_query = timed(lambda: snake.nearest(queries[:1], nodes), repeat=11)
    _, t_full = timed(lambda: snake.nearest(queries[:1], nodes, n_candidates=0), repeat=3)
    fast = snake.nearest(queries, nodes)
    full = snake.nearest(queries, nodes, n_candidates=0)
    miss = (fast.distance > full.distance * (1 + 1e-6)).double().mean()
    worst = ((fast.distance - full.distance) / full.distance).max()
    print("\n## Geodesic nearest neighbour, one query against 1,000 nodes")
    print(
        f"pre-filtered ({snake.config.n_candidates} candidates): {t_query * 1e3:.1f} ms  (target < 20 ms)"
    )
    print(f"exhaustive (1,000 snakes): {t_full * 1e3:.0f} ms  ratio {t_full / t_query:.0f}x")
    print(f"pre-filter miss rate over 50 queries: {miss:.1%} (worst excess distance {worst:.2%})")

    if CompiledManifold.available():
        cm = CompiledManifold(model, proj.config, snake.config)
        q0, nn = queries[0].numpy(), nodes.numpy()
        cm.nearest(q0, nn)  # compile, or load the disk cache
        _, t_comp = timed(lambda: cm.nearest(q0, nn), repeat=11)
        agree = sum(
            cm.nearest(q.numpy(), nn)[0] == int(i) for q, i in zip(queries, fast.index, strict=True)
        )
        print("\n## The same single query on the compiled path (torchmanifold.compiled)")
        print(
            f"pre-filtered: {t_comp * 1e3:.2f} ms  ratio torch/compiled {t_query / t_comp:.1f}x; "
            f"same node on {agree}/{len(queries)} queries"
        )


if __name__ == "__main__":
    main()
