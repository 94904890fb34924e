"""Plan the arm's tasks with cRRT and mRRT through the experiments' trial core, and measure each
path against the task's true constraint."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from torchmanifold import LSMLConfig

from ..experiments.trial import PlannerSettings, TaskSetup, prepare_task, run_trial
from .demonstrations import evaluator_for
from .evaluation import ArmEvaluator
from .robot import Arm
from .tasks import task, violation

LSML = LSMLConfig(manifold_dim=2, n_centres=25, theta_solver="ridge")
"""The arm's training settings. d = 2: each task's demonstrations are 1-D loops on a plane at a
fixed tool orientation, nested around the obstacle, and the tool IK fixes the arm's one
redundant joint; together they sample the 2-D sheet of configurations that put the tool on
that plane, which is what LSML can learn from them (the true constraint's manifold is 5-D for
carry and 3-D for wipe, but the demonstrations do not span it).

The warping field is solved in closed form (``theta_solver="ridge"``, the regularised
least-squares optimum) on 25 RBF centres. The arm's violations are tiny (the demonstrations
tilt the cup by 0.005 deg), so the field has to be
accurate to about 1e-4 rad between the loops: the default's 250 Adam steps leave it short of
the optimum, and more centres (50, 100) fit the servos' tracking noise and bend the field
between the loops; both made mRRT's paths tilt 3-20x the demonstrations. Measured by
projecting exact sheet configurations (tool IK on a grid of loops between and around the
demonstrated ones) and by mRRT's paths on every query (``robots/arm/tasks.py``)."""


@dataclass(frozen=True)
class ArmSetup:
    """What every trial of one arm task and query shares.

    Attributes:
        setup: the trial core's :class:`~robots.experiments.trial.TaskSetup` (start and goal:
            the query's configurations; the sampling box from the demonstrations).
        query: the query's label.
        demo_violation: {quantity: {"max", "mean"}} over every demonstration sample.
    """

    setup: TaskSetup
    query: str
    demo_violation: dict[str, dict[str, float]]


def prepare(
    arm: Arm,
    name: str,
    cache_dir: str | os.PathLike,
    query: int = 0,
    lsml: LSMLConfig = LSML,
    bound_margin: float = 0.5,
    bound_floor: float = 0.1,
) -> ArmSetup:
    """Train the task's manifold on its shipped demonstrations (or load it from the cache) and
    set up one of its queries: :func:`robots.experiments.prepare_task` with the arm's query.

    Args:
        arm: the arm.
        name: "carry" or "wipe".
        cache_dir: the model cache folder.
        query: index into the task's queries.
        lsml: training settings.
        bound_margin, bound_floor: the sampling box, as in
            :func:`robots.experiments.trial.sampling_box`.

    Raises:
        RobotError: a bad query index.
    """
    setup = prepare_task(name, cache_dir, lsml=lsml, robot=arm, bound_margin=bound_margin,
                         bound_floor=bound_floor, query=query)  # fmt: skip
    return ArmSetup(setup, setup.query, setup.demo_violation)


def trial(
    arm: Arm,
    s: ArmSetup,
    planner: str,
    seed: int,
    settings: PlannerSettings | None = None,
    evaluator: ArmEvaluator | None = None,
    models: dict | None = None,
) -> dict:
    """One planning run (:func:`robots.experiments.trial.run_trial`) with the task's evaluator,
    its record extended by the path's true constraint violation.

    Returns:
        The trial record plus ``query`` and ``violation`` ({quantity: {"max", "mean"}} along
        the path at the evaluator's resolution; None when no path was found).
    """
    t = task(s.setup.task)
    ev = evaluator or evaluator_for(arm, t)
    rec = run_trial(s.setup, planner, seed, settings, robot=arm, evaluator=ev, models=models)
    v = None
    if rec["success"]:
        v = violation(arm, t, np.asarray(rec["path"]), ev.config.resolution).summary()
    return {**rec, "query": s.query, "violation": v}


def measure(
    arm: Arm,
    names: tuple[str, ...],
    seeds: range,
    cache_dir: str | os.PathLike,
    queries: tuple[int, ...] | None = None,
    planners: tuple[str, ...] = ("cRRT", "mRRT"),
    settings: PlannerSettings | None = None,
) -> tuple[list[dict], dict[str, ArmSetup]]:
    """Every (task, query, planner, seed) trial.

    Args:
        arm: the arm.
        names: the tasks.
        seeds: the planners' seeds.
        cache_dir: the model cache.
        queries: query indices (default all of each task's).
        planners: planner names of the experiments' registry.
        settings: planner settings (default Table 1's).

    Returns:
        The trial records (:func:`trial`, plus ``vertex_violation``: the same measure at the
        path's vertices only, without the straight edges between them) and the setups by
        "<task>/<query index>".
    """
    records, setups, models = [], {}, {}
    for name in names:
        t = task(name)
        ev = evaluator_for(arm, t)
        for qi in range(len(t.queries)) if queries is None else queries:
            s = prepare(arm, name, cache_dir, qi)
            setups[f"{name}/{qi}"] = s
            for planner in planners:
                for seed in seeds:
                    rec = trial(arm, s, planner, seed, settings, ev, models)
                    rec["query_index"] = qi
                    rec["vertex_violation"] = (
                        violation(arm, t, np.asarray(rec["path"]), np.inf).summary()
                        if rec["success"]
                        else None
                    )
                    records.append(rec)
    return records, setups


def summarise(records: list[dict], setups: dict[str, ArmSetup]) -> list[dict]:
    """One row per (task, planner): success, samples, invalid samples, planning time, and the
    primary constraint violation along the paths against the demonstrations' own.

    Returns:
        Rows with ``task``, ``planner``, ``runs``, ``success``, ``samples`` and ``invalid``
        (means over all runs), ``time_s`` (mean planning time), ``quantity``,
        ``demo_max``/``demo_mean`` (the demonstrations'), ``max`` (largest along any found
        path), ``median_max`` (median over paths of each path's largest), ``mean`` (mean over
        paths of each path's mean), ``vertex_max`` (largest at the paths' vertices), ``ratio``
        (max / demo_max) and ``within_3x`` (fraction of paths whose largest is within 3x the
        demonstrations' largest); and for a task with a second quantity the same as
        ``<quantity>_max`` / ``<quantity>_mean``.
    """
    rows = []
    keys = sorted({(r["task"], r["planner"]) for r in records}, key=lambda k: (k[0], k[1]))
    for name, planner in keys:
        rs = [r for r in records if r["task"] == name and r["planner"] == planner]
        demo = next(s for k, s in setups.items() if k.startswith(f"{name}/")).demo_violation
        quantities = list(demo)
        primary = quantities[0]
        ok = [r for r in rs if r["success"]]
        row = {
            "task": name,
            "planner": planner,
            "runs": len(rs),
            "success": len(ok) / len(rs),
            "samples": float(np.mean([r["n_samples"] for r in rs])),
            "invalid": float(np.mean([r["n_invalid"] for r in rs])),
            "time_s": float(np.mean([r["planning_time_s"] for r in rs])),
            "quantity": primary,
            "demo_max": demo[primary]["max"],
            "demo_mean": demo[primary]["mean"],
        }
        if ok:
            maxes = np.array([r["violation"][primary]["max"] for r in ok])
            row.update(
                max=float(maxes.max()),
                median_max=float(np.median(maxes)),
                mean=float(np.mean([r["violation"][primary]["mean"] for r in ok])),
                vertex_max=float(max(r["vertex_violation"][primary]["max"] for r in ok)),
                ratio=float(maxes.max() / demo[primary]["max"]),
                within_3x=float(np.mean(maxes <= 3 * demo[primary]["max"])),
            )
            for q in quantities[1:]:
                row[f"{q}_max"] = float(max(r["violation"][q]["max"] for r in ok))
                row[f"{q}_mean"] = float(np.mean([r["violation"][q]["mean"] for r in ok]))
                row[f"{q}_demo_max"] = demo[q]["max"]
        rows.append(row)
    return rows


__all__ = ["LSML", "ArmSetup", "prepare", "trial", "measure", "summarise"]
