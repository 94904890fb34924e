"""Run the Table 1 experiment: train (or load) each task's manifold, then cRRT and mRRT trials
in parallel processes on the MuJoCo evaluator."""

from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

import torchmanifold
from planners import PlanningProblem, neighbour_step_size

from ..demonstrations import load as load_demos
from ..khr2hv import load as load_robot
from ..sim import RolloutEvaluator
from . import backends
from .config import ExperimentConfig


@dataclass
class TaskSetup:
    """Everything the trials of one task share.

    Attributes:
        task: task name.
        checkpoint: path of the trained manifold.
        step_size: dx, the mean geodesic distance between neighbouring training points [rad].
        start, goal: (dim,) the original demonstration's first and last point.
        lower, upper: (dim,) sampling box.
        tolerance: goal tolerance [rad].
        training: summary of the LSML training (or of the cached one).
    """

    task: str
    checkpoint: str
    step_size: float
    start: list[float]
    goal: list[float]
    lower: list[float]
    upper: list[float]
    tolerance: float
    training: dict


def _cache_key(demos, cfg: ExperimentConfig) -> str:
    """Hash of the demonstrations, the LSML config and torchmanifold's source: a model trained
    by other code, even one differing only in rounding, is never reused."""
    h = hashlib.sha256()
    h.update(json.dumps([t.tolist() for t in demos.trajectories]).encode())
    h.update(repr(cfg.lsml).encode())
    for src in sorted(Path(torchmanifold.__file__).parent.glob("*.py")):
        h.update(src.read_bytes())
    return h.hexdigest()[:16]


def prepare_task(task: str, cfg: ExperimentConfig, robot) -> TaskSetup:
    """Train the task's manifold on its three demonstrations, or load the checkpoint saved for
    the same data and LSML config; derive the step size, problem and sampling box."""
    demos = load_demos(task)
    trajs = [torch.tensor(t) for t in demos.trajectories]
    path = Path(cfg.out) / "models" / f"{task}-{_cache_key(demos, cfg)}.safetensors"
    if path.is_file():
        model = torchmanifold.load(path)
        training = dict(torchmanifold.read_metadata(path)["extra"]["training"], cached=True)
    else:
        model, rep = torchmanifold.fit_lsml(trajs, cfg.lsml)
        training = {
            "heldout_error": rep.heldout_error,
            "train_error": rep.train_error,
            "n_pairs": rep.n_pairs,
            "n_cross_pairs": rep.n_cross_pairs,
            "time_s": rep.time_s,
            "cached": False,
        }
        torchmanifold.save(
            model, path, extra={"task": task, "training": training, "lsml": asdict(cfg.lsml)}
        )
    dx = neighbour_step_size(model, trajs)
    allq = np.concatenate(demos.trajectories)
    lo, hi = allq.min(0), allq.max(0)
    pad = np.maximum(cfg.bound_margin * (hi - lo), cfg.bound_floor)
    lower = np.maximum(lo - pad, robot.planning_lower)
    upper = np.minimum(hi + pad, robot.planning_upper)
    return TaskSetup(
        task,
        str(path),
        dx,
        demos.start.tolist(),
        demos.goal.tolist(),
        lower.tolist(),
        upper.tolist(),
        cfg.tolerance_steps * dx,
        training,
    )


_WORKER: dict = {}


def _init_worker(rollout_cfg) -> None:
    torch.set_num_threads(1)
    robot = load_robot()
    _WORKER["robot"] = robot
    _WORKER["evaluator"] = RolloutEvaluator(robot, rollout_cfg)
    _WORKER["models"] = {}


def run_trial(setup: TaskSetup, planner: str, trial: int, cfg: ExperimentConfig) -> dict:
    """One planning run; returns a JSON-serialisable record (metrics and path)."""
    ev = _WORKER["evaluator"]
    t = lambda v: torch.tensor(v, dtype=torch.float64)  # noqa: E731
    problem = PlanningProblem(
        t(setup.start),
        t(setup.goal),
        t(setup.lower),
        t(setup.upper),
        setup.tolerance,
        names=_WORKER["robot"].planning_joints,
    )
    seed = cfg.seed + trial
    result = backends.get(planner)(problem, ev, setup, cfg, seed, _WORKER["models"])
    m = result.metrics
    return {
        "task": setup.task,
        "planner": planner,
        "trial": trial,
        "seed": seed,
        "status": result.status.value,
        "success": result.success,
        "path_length": m.path_length,
        "n_samples": m.n_samples,
        "tree_size": m.tree_size,
        "n_invalid": m.n_invalid,
        "smoothness": m.smoothness,
        "iterations": m.iterations,
        "n_projection_failures": m.n_projection_failures,
        "wall_time_s": m.wall_time_s,
        "evaluator_time_s": m.evaluator_time_s,
        "goal_distance": result.goal_distance,
        "invalid_reasons": dict(result.invalid_reasons),
        "path": result.path.tolist(),
    }


def _run_local(jobs, cfg):
    _init_worker(cfg.rollout)
    for job in jobs:
        yield run_trial(*job, cfg)


def run(cfg: ExperimentConfig, progress: bool = True) -> dict:
    """Prepare every task, run all trials, and return setups, records and timing."""
    t0 = time.perf_counter()
    robot = load_robot()
    setups = {task: prepare_task(task, cfg, robot) for task in cfg.tasks}
    t_prep = time.perf_counter() - t0
    jobs = [
        (setups[task], planner, trial)
        for task in cfg.tasks
        for trial in range(cfg.trials)
        for planner in cfg.planners
    ]
    records = []
    bar = tqdm(total=len(jobs), desc="trials", disable=not progress)
    if cfg.workers == 1:
        for rec in _run_local(jobs, cfg):
            records.append(rec)
            bar.update()
    else:
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(
            cfg.workers, mp_context=ctx, initializer=_init_worker, initargs=(cfg.rollout,)
        ) as ex:
            futures = [ex.submit(run_trial, *job, cfg) for job in jobs]
            for f in as_completed(futures):
                records.append(f.result())
                bar.update()
                bar.set_postfix_str(f"{records[-1]['task']} {records[-1]['planner']}")
    bar.close()
    records.sort(key=lambda r: (cfg.tasks.index(r["task"]), r["planner"], r["trial"]))
    return {
        "setups": {k: asdict(v) for k, v in setups.items()},
        "records": records,
        "prepare_time_s": t_prep,
        "total_time_s": time.perf_counter() - t0,
    }
