"""Record the projection, nearest-node and walk queries of one mRRT run on the kick manifold.

Writes ``mrrt_kick_model.safetensors`` (the kick task's LSML, trained as the experiment trains
it) and ``mrrt_kick_queries.npz`` (every query the planner asked, with the torch path's
answers) next to this file, with the numerics they were made in
(:func:`torchmanifold.numerics.describe`: the mode, the CPU, torch's capability).
``tests/torchmanifold/test_compiled.py`` replays them through both the torch and the compiled
paths; ``benchmarks/bench_mrrt.py`` times them. It runs pinned (it re-executes itself under the
pinned numerics), so the recording is the same on any x86-64 CPU. Rerun only when the planner's
queries change:

    PYTHONPATH=. OMP_NUM_THREADS=1 .venv/bin/python tests/data/record_mrrt_queries.py
"""

from __future__ import annotations

from torchmanifold import numerics

numerics.apply("pinned")  # before torch loads: may re-execute this script

import json  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

import torchmanifold  # noqa: E402
from planners import ManifoldRRT, ManifoldRRTConfig, PlanningProblem  # noqa: E402
from planners.space import TorchLSMLSpace  # noqa: E402
from robots.experiments.config import ExperimentConfig  # noqa: E402
from robots.experiments.table1 import prepare_task  # noqa: E402
from robots.khr2hv import load as load_robot  # noqa: E402
from robots.sim import RolloutEvaluator  # noqa: E402

HERE = Path(__file__).parent


class _Recorder(TorchLSMLSpace):
    """mRRT's torch space (the reference), logging every projection and nearest-node query with
    the torch answers."""

    def __init__(self, model, projection, snake, dx: float):
        super().__init__(model, projection, snake)
        self.dx = dx
        self.projections: list = []
        self.nearests: list = []
        self.nodes = np.zeros((0, model.ambient_dim))

    def project(self, x):
        point, ok = super().project(x)
        self.projections.append((x.copy(), point.copy(), ok))
        return point, ok

    def nearest(self, query, nodes):
        near = super().nearest(query, nodes)
        n = np.asarray(nodes)
        assert np.array_equal(self.nodes[: min(len(n), len(self.nodes))], n[: len(self.nodes)])
        if len(n) > len(self.nodes):
            self.nodes = n.copy()
        step = self.walk(near.path, self.dx)
        self.nearests.append((query.copy(), len(n), near.index, step.copy()))
        return near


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
        rec = _Recorder(model, mc.projection, mc.snake, setup.step_size)
        result = ManifoldRRT(problem, evaluator, model, mc, space=rec).solve()
        print(seed, result.status, result.metrics)
        offset = sum(len(n) for n in nodes)
        for x, p, c in rec.projections:
            out["px"].append(x)
            out["pp"].append(p)
            out["pc"].append(c)
        for q, m, i, step in rec.nearests:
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
        numerics=np.array(json.dumps(numerics.describe())),
    )
    print(f"{len(out['px'])} projections, {len(out['nq'])} nearest queries, {iters} iterations")


if __name__ == "__main__":
    main()
