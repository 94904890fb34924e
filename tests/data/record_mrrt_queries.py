"""Record the projection, nearest-node and walk queries of one mRRT run on the kick manifold.

Writes ``mrrt_kick_model.safetensors`` (the kick task's LSML, trained as the experiment trains
it) and ``mrrt_kick_queries.npz`` (every query the planner asked, with the torch path's
answers) next to this file. ``tests/torchmanifold/test_compiled.py`` replays them through both
the torch and the compiled paths; ``benchmarks/bench_mrrt.py`` times them. Rerun only when the
planner's queries change:

    PYTHONPATH=. OMP_NUM_THREADS=1 .venv/bin/python tests/data/record_mrrt_queries.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import torch

import torchmanifold
from planners import ManifoldRRT, ManifoldRRTConfig, PlanningProblem
from robots.experiments.config import ExperimentConfig
from robots.experiments.table1 import prepare_task
from robots.khr2hv import load as load_robot
from robots.sim import RolloutEvaluator

HERE = Path(__file__).parent


class _Recorder:
    """Wraps a planner's Projection and Snake; logs every query and the torch answer."""

    def __init__(self, planner: ManifoldRRT, dx: float):
        self.proj, self.snake, self.dx = planner.projection, planner.snake, dx
        self.project: list = []
        self.nearest: list = []
        self.nodes = np.zeros((0, planner.model.ambient_dim))

    def __call__(self, x, start=None):
        res = self.proj(x, start)
        self.project.append(
            (x[0].numpy().copy(), res.points[0].numpy().copy(), bool(res.converged[0]))
        )
        return res

    def nearest_fn(self, q, nodes):
        res = self.snake.nearest(q, nodes)
        n = nodes.numpy()
        assert np.array_equal(self.nodes[: min(len(n), len(self.nodes))], n[: len(self.nodes)])
        if len(n) > len(self.nodes):
            self.nodes = n.copy()
        step = torchmanifold.walk(res.paths, self.dx).points[0]
        self.nearest.append((q[0].numpy().copy(), len(n), int(res.index[0]), step.numpy()))
        return res


def main(seeds: tuple[int, ...] = (0, 1, 2), max_iterations: int = 3000) -> None:
    torch.set_num_threads(1)
    cfg = ExperimentConfig(tasks=("kick",), out=Path(tempfile.mkdtemp()))
    robot = load_robot()
    setup = prepare_task("kick", cfg.models_dir, robot=robot)
    model = torchmanifold.load(setup.checkpoint)
    torchmanifold.save(model, HERE / "mrrt_kick_model.safetensors", extra={"task": "kick"})
    t = lambda v: torch.tensor(v, dtype=torch.float64)  # noqa: E731
    problem = PlanningProblem(
        t(setup.start),
        t(setup.goal),
        t(setup.lower),
        t(setup.upper),
        cfg.tolerance_steps * setup.step_size,
    )
    evaluator = RolloutEvaluator(robot, cfg.rollout)
    out: dict[str, list] = {k: [] for k in ("px", "pp", "pc", "nq", "nm", "no", "ni", "ns")}
    nodes, iters, ev_time, wall = [], 0, 0.0, 0.0
    for seed in seeds:
        mc = ManifoldRRTConfig(
            step_size=setup.step_size,
            goal_bias=cfg.goal_bias,
            max_iterations=max_iterations,
            seed=seed,
            manifold_tolerance=0.05,
        )
        planner = ManifoldRRT(problem, evaluator, model, mc)
        rec = _Recorder(planner, setup.step_size)

        class _SnakeProxy:
            def __getattr__(self, name, rec=rec):
                return getattr(rec.snake, name)

            def nearest(self, q, nodes, rec=rec):
                return rec.nearest_fn(q, nodes)

        planner.projection, planner.snake = rec, _SnakeProxy()
        result = planner.solve()
        print(seed, result.status, result.metrics)
        offset = sum(len(n) for n in nodes)
        for x, p, c in rec.project:
            out["px"].append(x)
            out["pp"].append(p)
            out["pc"].append(c)
        for q, m, i, step in rec.nearest:
            out["nq"].append(q)
            out["nm"].append(m)
            out["no"].append(offset)
            out["ni"].append(i)
            out["ns"].append(step)
        nodes.append(rec.nodes)
        iters += result.metrics.iterations
        ev_time += result.metrics.evaluator_time_s
        wall += result.metrics.wall_time_s
    np.savez_compressed(
        HERE / "mrrt_kick_queries.npz",
        project_x=np.stack(out["px"]),
        project_point=np.stack(out["pp"]),
        project_converged=np.array(out["pc"]),
        nearest_query=np.stack(out["nq"]),
        nearest_m=np.array(out["nm"]),
        nearest_offset=np.array(out["no"]),
        nearest_index=np.array(out["ni"]),
        walk_point=np.stack(out["ns"]),
        nodes=np.concatenate(nodes),
        dx=np.array(setup.step_size),
        iterations=np.array(iters),
        evaluator_time_s=np.array(ev_time),
        wall_time_s=np.array(wall),
        edge=np.stack([problem.start.numpy(), out["pp"][0]]),
    )
    print(f"{len(out['px'])} projections, {len(out['nq'])} nearest queries, {iters} iterations")


if __name__ == "__main__":
    main()
