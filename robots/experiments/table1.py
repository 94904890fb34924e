"""Run the Table 1 experiment: train (or load) each task's manifold, run every planner's trials
(default cRRT and mRRT)
through the sweep runner (:mod:`robots.runner`), execute every found path as one continuous
motion, and write the results folder as one set."""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from torchmanifold import numerics

from ..runner import Job, ResultSet, RunnerConfig, run_jobs
from .config import ExperimentConfig
from .state_trial import is_state_planner
from .state_trial import prepare as prepare_state
from .trial import TaskSetup, TrialWorker, prepare_task, task_driver


def job_id(task: str, planner: str, trial: int) -> str:
    """The id of one trial's job: ``"<task>/<planner>/trial-003"``."""
    return f"{task}/{planner}/trial-{trial:03d}"


def make_jobs(cfg: ExperimentConfig, setups: dict[str, TaskSetup]) -> list[Job]:
    """One job per task x trial x planner (in that order).

    A job's params are its :class:`~robots.experiments.trial_spec.TrialSpec`'s JSON: the
    task's setup (without the training timings and cache flags, which would make a resumed
    run's jobs differ), the planner, the seed ``cfg.seed + trial``, the planner settings, the
    execution settings and the label ``{"trial": i}``.
    """
    from .trial_spec import TrialSpec

    jobs = []
    for name, setup in setups.items():
        for trial in range(cfg.trials):
            for planner in cfg.planners:
                spec = TrialSpec(setup, planner, cfg.seed + trial, cfg.settings,
                                 execution=cfg.execution, labels={"trial": trial})  # fmt: skip
                jobs.append(Job(job_id(name, planner, trial), spec.to_json()))
    return jobs


def prepare(
    cfg: ExperimentConfig, robots: dict | None = None, progress: bool = False
) -> dict[str, TaskSetup]:
    """Each task's setup, keyed by task name (trains or loads the cached manifolds, and the
    phase manifolds where a stateful planner runs), on the robot each task names.

    Args:
        cfg: the experiment's settings.
        robots: {robot name: loaded robot} to reuse (filled with the robots loaded here).
        progress: print what is being prepared.
    """
    robots = {} if robots is None else robots
    setups = {}
    for t in cfg.tasks:
        if progress:
            print(f"preparing task {t} (training or loading its manifold)", flush=True)
        drv = task_driver(t)
        if drv.name not in robots:
            robots[drv.name] = drv.load()
        s = prepare_task(
            t,
            cfg.models_dir,
            lsml=cfg.lsml,
            robot=robots[drv.name],
            bound_margin=cfg.bound_margin,
            bound_floor=cfg.bound_floor,
        )
        if any(is_state_planner(p) for p in cfg.planners):
            if progress:
                print(f"preparing task {t} for the stateful planners (its phase manifold)",
                      flush=True)  # fmt: skip
            prepare_state(s, robots[drv.name])  # trained here once, loaded by the workers
        setups[s.task] = s
    return setups


def records_path(cfg: ExperimentConfig) -> Path:
    """Where :func:`run` streams the trial records: ``<parent>/.<name>.work/records.jsonl`` of
    ``cfg.out`` (the :class:`robots.runner.ResultSet` work folder, kept across runs)."""
    out = Path(os.path.abspath(cfg.out))
    return out.parent / f".{out.name}.work" / "records.jsonl"


def model_hashes(setups: dict[str, TaskSetup]) -> dict[str, str]:
    """The SHA-256 of each task's model tensors (:func:`torchmanifold.tensor_sha256`)."""
    import torchmanifold

    load, digest = torchmanifold.load, torchmanifold.tensor_sha256
    return {k: digest(load(v.checkpoint)) for k, v in setups.items()}


def failed_trials(jobs: list[Job], summary) -> list[dict[str, Any]]:
    """The failed jobs of a run as ``{"job_id", "task", "planner", "trial", "error"}``, in job
    order (the failure policy: :mod:`robots.experiments.trial_spec`)."""
    errors = {f.job_id: f.error for f in summary.failures}
    out = []
    for j in jobs:
        if j.id in errors:
            p = j.params
            out.append({"job_id": j.id, "task": p["setup"]["task"], "planner": p["planner"],
                        "trial": p["labels"]["trial"], "error": errors[j.id]})  # fmt: skip
    return out


def run(
    cfg: ExperimentConfig,
    *,
    runner: RunnerConfig | None = None,
    resume: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Run Table 1 and write its results folder ``cfg.out`` as one set.

    The folder is checked (and locked against a second run) before any training. Trial records
    stream to ``<out's parent>/.<out's name>.work/records.jsonl`` as they finish, so an
    interrupted run resumes with ``resume=True``. The files (``trials.csv``, ``trials.json``,
    ``table1.md``, ``bars.png``, filmstrips and GIFs, ``records.jsonl``, ``result_set.json``)
    and the report ``report.md``, written last, are swapped in together: a reader never sees
    files of two runs.

    Args:
        cfg: the experiment's settings.
        runner: how to run the trials (backend, workers, address, retries); its
            ``records_path`` and ``progress`` are set by this function (to
            :func:`records_path` and ``progress``). Default: the local backend with
            ``cfg.workers`` workers.
        resume: keep the finished trials of an interrupted run with the same jobs (also on
            when ``runner.resume`` is).
        progress: print what is being prepared and show the runner's progress bar.

    Returns:
        ``{"config", "setups", "records", "prepare_time_s", "total_time_s", "run_id",
        "numerics", "model_sha256", "failures", "n_failed", "report"}``: ``numerics`` is this
        process's
        :func:`torchmanifold.numerics.describe` (the workers inherit it), ``model_sha256`` the
        :func:`torchmanifold.tensor_sha256` of each task's manifold; the records are
        :func:`run_trial`'s plus ``trial``, in task, planner,
        trial order; ``failures`` the trials whose worker raised (:func:`failed_trials`: the
        run goes on without them, the table counts them and the report names them; the
        command exits 1); ``report`` is the report's path.

    Raises:
        robots.runner.OutputDirError: ``cfg.out`` is unusable or in use (before any work).
        robots.runner.RunInterrupted: SIGINT/SIGTERM; the finished trials stay for a resume.
    """
    from . import report

    t0 = time.perf_counter()
    with ResultSet(cfg.out) as rs:  # checks --out before any training
        setups = prepare(cfg, progress=progress)
        t_prep = time.perf_counter() - t0
        jobs = make_jobs(cfg, setups)
        base = runner or RunnerConfig(workers=cfg.workers)
        rc = dataclasses.replace(
            base, records_path=rs.records_path, resume=resume or base.resume, progress=progress
        )
        summary = run_jobs(jobs, TrialWorker, rc, context={"rollout": asdict(cfg.rollout)})
        failures = failed_trials(jobs, summary)
        order = {j.id: k for k, j in enumerate(jobs)}
        names = list(setups)
        ok = [r for r in summary.records if r.ok]  # the failed ones are in ``failures``
        records = [r.record for r in sorted(ok, key=lambda r: order[r.job_id])]
        records.sort(key=lambda r: (names.index(r["task"]), r["planner"], r["trial"]))
        results = {
            "config": cfg.to_json(),
            "setups": {k: v.to_json() for k, v in setups.items()},
            "records": records,
            "prepare_time_s": t_prep,
            "total_time_s": 0.0,
            "run_id": rs.run_id,
            "numerics": numerics.describe(),
            "model_sha256": model_hashes(setups),
            "failures": failures,
            "n_failed": len(failures),
            "runner": {
                "backend": rc.backend,
                "workers": rc.workers,
                "n_resumed": summary.n_resumed,
            },  # fmt: skip
        }
        path = report.write_set(results, cfg, rs, t0=t0)
    results["report"] = str(path)
    return results


__all__ = ["run", "prepare", "make_jobs", "job_id", "records_path", "model_hashes"]
