"""`mrrt goals`: plan to held-out task-space targets of each task's demonstration family.

The generalisation experiment (issue 10, item 4). For each task (step, kick, backstep) the
manifold is trained on its family (:func:`robots.demonstrations.load_family`) *minus* held-out
parameter values; each held-out demonstration gives a target, the final position of its swing
sole relative to the stance sole (kinematics of its last sample, the frame of
:func:`robots.sim.relative_swing`). A held-out value between the smallest and the largest trained
value is an *interpolation* target, one outside that range an *extrapolation* target.

The goal configuration of a target is solved on the learned manifold
(:func:`robots.solve_task_goal` with the task's end support, no farther from the manifold than
mRRT accepts); each planner (``--planners``, default cRRT and mRRT) then plans from the family's
common standing start to that same goal,
each successful path is executed as one continuous motion (:func:`robots.sim.execute`, default
:class:`~robots.sim.ExecutionConfig`) and its *physical* foot error at the end is measured
against the target. A target without a goal ("unreachable: best error X mm", or "unstable") is
not planned: its trials are recorded as unsuccessful with that reason.

Default held-out design (:data:`HOLDOUT`), leave one out: four targets per task, each with its
own manifold trained on the family without it. The smallest and the largest family value are
extrapolation targets (trained on the rest, whose range then stops one family spacing short of
the target); two inner values are interpolation targets. ``--together`` holds a task's values
out of one training set instead. ``--quick``: one interpolation target and the upper
extrapolation target per task, 2 trials, 1000 iterations.

Lateral targets (:data:`LATERAL`, kind "lateral"), beside the length family: the nominal
demonstration's final swing-sole position moved sideways (y, stance frame) by about +-10 mm,
a direction no demonstration varies; planned on the manifold of the whole family (nothing held
out). ``--quick`` keeps the +10 mm one; ``--no-lateral`` drops them.

Outputs (one :class:`robots.runner.ResultSet`): ``trials.csv`` (one row per task x target x
planner x trial), ``targets.csv`` and ``goals.json`` (the split, the target, the solver's status
and error per target), ``goals.png`` (success, executable rate and physical error against the
target parameter), ``records.jsonl`` and ``report.md``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..demonstrations import TARGETS, Task, load_family
from ..exceptions import RobotError
from ..task_goals import TaskGoalConfig, solve_task_goal, swing_pose
from . import cli_common
from .goals_cli import (  # noqa: F401  (add_arguments, holdout_arg: the CLI's, re-exported)
    HOLDOUT,
    LATERAL,
    QUICK_HOLDOUT,
    QUICK_LATERAL,
    TASKS,
    add_arguments,
    family_split,
    holdout_arg,
)
from .planner_choice import DEFAULT_PLANNERS, check_planners
from .trial import (
    PlannerSettings,
    TaskSetup,
    TrialWorker,
    execution_config,
    prepare_task,
    task_driver,
)

KINDS = ("interpolation", "extrapolation", "lateral")

COLUMNS = (
    "task", "target", "kind", "planner", "trial", "success", "executable", "task_error_mm",
    "n_samples", "n_invalid", "planning_time_s",
    "parameter", "value", "seed", "goal_status", "goal_error_mm", "exec_reason", "end_support",
    "path_length", "tree_size", "iterations",
)  # fmt: skip
"""Columns of ``trials.csv``: the issue's eleven first, then context."""


@dataclass(frozen=True)
class GoalsConfig:
    """One run of the goals experiment.

    Attributes:
        tasks: tasks among "step", "kick", "backstep".
        trials: trials per target and planner; trial i of both planners uses seed ``seed + i``.
        seed: base seed.
        holdout: per task, the held-out parameter values (each a member of the family); tasks
            missing here use :data:`HOLDOUT`.
        leave_one_out: each held-out value gets its own manifold, trained on every other
            family member (default); False: a task's held-out values are held out together.
        settings: planner settings, the same for every task and target.
        planners: planner names in the registry, in the tables' and plot's order.
        baseline: the planner the others' sample counts are compared with (one of
            ``planners``; None: the first).
        execution: the continuous execution's timing settings (fields of
            :class:`~robots.sim.ExecutionConfig` as a dict; ``{}``: defaults).
        solver: the goal solver's settings; default ``TaskGoalConfig.for_mrrt`` of
            ``settings.manifold_tolerance`` (a goal that mRRT would refuse is no goal).
        lateral: sideways offsets [m] of the lateral targets (every task; :data:`LATERAL`);
            ``()``: none.
        bound_margin: see :func:`robots.experiments.prepare_task`.
        bound_floor: see :func:`robots.experiments.prepare_task` [rad].
    """

    tasks: tuple[str, ...] = TASKS
    trials: int = 10
    seed: int = 0
    holdout: Mapping[str, tuple[float, ...]] = field(default_factory=lambda: dict(HOLDOUT))
    leave_one_out: bool = True
    settings: PlannerSettings = field(default_factory=PlannerSettings)
    planners: tuple[str, ...] = DEFAULT_PLANNERS
    baseline: str | None = None
    execution: Mapping[str, Any] = field(default_factory=dict)
    solver: TaskGoalConfig | None = None
    bound_margin: float = 0.5
    bound_floor: float = 0.1
    lateral: tuple[float, ...] = LATERAL

    def __post_init__(self) -> None:
        lat = tuple(self.lateral)
        if len(set(lat)) != len(lat) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v != 0
            for v in lat
        ):
            raise RobotError(f"lateral must be distinct finite non-zero offsets [m]; got {lat!r}")
        object.__setattr__(self, "lateral", tuple(float(v) for v in lat))
        if not self.tasks or len(set(self.tasks)) != len(self.tasks):
            raise RobotError(f"tasks must be distinct names among {TASKS}; got {self.tasks!r}")
        for t in self.tasks:
            if t not in TASKS:
                raise RobotError(f"unknown task {t!r}; choose among {TASKS}")
        for name in ("trials",):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise RobotError(f"{name} must be an integer >= 1; got {v!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise RobotError(f"seed must be an integer >= 0; got {self.seed!r}")
        from ..runner import check_job_count

        planners, baseline = check_planners(self.planners, self.baseline)
        object.__setattr__(self, "planners", planners)
        object.__setattr__(self, "baseline", baseline)
        n_targets = sum(len(self.held_out(t)) for t in self.tasks)
        check_job_count(
            n_targets * len(self.planners) * self.trials,
            f"{n_targets} targets x {len(self.planners)} planners x {self.trials} trials",
        )

    def held_out(self, task: str) -> tuple[float, ...]:
        return tuple(self.holdout.get(task, HOLDOUT[task]))

    def splits(self, task: str) -> list[tuple[float, ...]]:
        """The held-out sets of a task, one manifold each."""
        held = self.held_out(task)
        return [(v,) for v in held] if self.leave_one_out else [held]

    def solver_config(self) -> TaskGoalConfig:
        if self.solver is not None:
            return self.solver
        return TaskGoalConfig.for_mrrt(self.settings.manifold_tolerance)


@dataclass(frozen=True)
class Target:
    """One held-out target of a task.

    Attributes:
        task: the task.
        label: its name in tables and job ids ("step_length=0.035").
        kind: "interpolation" or "extrapolation".
        parameter: the family parameter's name.
        value: the held-out (commanded) parameter value [m].
        index: the held-out demonstration's index in the family.
        position: (3,) the target: the demonstration's final swing-sole position in the stance
            frame [m].
        train_range: (lo, hi) the trained parameter values' range [m].
    """

    task: str
    label: str
    kind: str
    parameter: str
    value: float
    index: int
    position: tuple[float, float, float]
    train_range: tuple[float, float]


def final_swing_position(kin, q, stance: str = "r") -> np.ndarray:
    """(3,) the swing sole's position in the stance frame of a configuration [m].

    Args:
        kin: a :class:`robots.Kinematics`.
        q: (10,) planning configuration [rad].
        stance: the stance foot, "l" or "r".
    """
    x = torch.as_tensor(np.asarray(q, dtype=float), dtype=kin.dtype).reshape(1, -1)
    with torch.no_grad():
        return swing_pose(kin, x, stance)[0][0].numpy().copy()


def family_task(task: str) -> Task:
    """The task with its family as demonstrations (and its shipped task-space target)."""
    return Task(task, load_family(task), None, TARGETS[task])


def make_targets(task: str, held_out: Sequence[float], robot) -> tuple[list[int], list[Target]]:
    """The training indices and the :class:`Target` of every held-out value of a task."""
    demos = load_family(task)
    train, held = family_split(task, held_out)
    name = demos.parameter["name"]
    lo = min(demos.parameters[i] for i in train)
    hi = max(demos.parameters[i] for i in train)
    from ..sim import Kinematics

    kin = Kinematics(robot)
    stance = TARGETS[task].stance_foot
    targets = []
    for i, kind in held:
        v = float(demos.parameters[i])
        pos = final_swing_position(kin, demos.trajectories[i][-1], stance)
        targets.append(
            Target(task, f"{name}={v:g}", kind, name, v, i, tuple(map(float, pos)), (lo, hi))
        )
    return train, targets


def lateral_targets(task: str, offsets: Sequence[float], robot) -> list[Target]:
    """The lateral :class:`Target` of each sideways offset [m]: the nominal demonstration's
    final swing-sole position (stance frame) moved by the offset along y."""
    from ..sim import Kinematics

    demos = load_family(task)
    tt = TARGETS[task]
    values = list(demos.parameters)
    i = int(np.argmin([abs(v - tt.nominal) for v in values]))
    end = final_swing_position(Kinematics(robot), demos.trajectories[i][-1], tt.stance_foot)
    return [
        Target(
            task,
            f"lateral_y={1e3 * dy:+g}mm",
            "lateral",
            "lateral_y",
            float(dy),
            i,
            tuple(map(float, end + np.array([0.0, dy, 0.0]))),
            (0.0, 0.0),
        )  # fmt: skip
        for dy in offsets
    ]


def solve_goals(setup: TaskSetup, targets: Sequence[Target], robot, evaluator, config) -> list:
    """The goal solver's result per target (on the setup's learned manifold)."""
    import torchmanifold

    model = torchmanifold.load(setup.checkpoint)
    return [
        solve_task_goal(
            robot,
            model,
            t.position,
            stance=setup.stance,
            end_support=setup.end_support,
            evaluator=evaluator,
            config=config,
        )
        for t in targets
    ]


def demonstration_reference(robot, t: Target, evaluator, execution=None, every: int = 10) -> dict:
    """The held-out demonstration itself, executed like a planned path (every ``every``-th
    sample a vertex) with its own target: the physical error a perfect plan would leave
    (the servos stop short under load)."""
    from ..sim import execute

    demo = np.asarray(load_family(t.task).trajectories[t.index])
    path = np.concatenate([demo[::every], demo[-1:]]) if (len(demo) - 1) % every else demo[::every]
    tt = TARGETS[t.task]
    res = execute(robot, path, execution_config(execution), evaluator,
                  target=t.position, stance=tt.stance_foot, end_support=tt.end_support)  # fmt: skip
    return {"executable": bool(res.valid), "reason": res.reason, "task_error_mm": res.task_error_mm}


def _goal_json(g) -> dict[str, Any]:
    return {
        "status": g.status,
        "message": g.message,
        "error_mm": g.error_mm,
        "off_manifold": g.off_manifold,
        "support": g.support,
        "projection_start": g.projection_start,
        "q": g.q.tolist(),
        "swing_position": g.swing_position.tolist(),
        "solve_time_s": g.time_s,
    }


def _job_id(t: Target, planner: str, trial: int) -> str:
    return f"{t.task}/{t.label}/{planner}/trial-{trial:03d}"


def build_jobs(cfg: GoalsConfig, plan: Sequence[dict]):
    """The runner's jobs: every task x target with a goal x planner x trial."""
    from ..runner import Job
    from .trial_spec import TrialSpec

    jobs = []
    execution = execution_config(cfg.execution)
    for item in plan:
        for t, g in zip(item["targets"], item["goals"], strict=True):
            if g["status"] != "ok":
                continue
            for planner in cfg.planners:
                for trial in range(cfg.trials):
                    spec = TrialSpec(
                        item["setup"], planner, cfg.seed + trial, cfg.settings,
                        goal=g["q"], target=t.position, execution=execution,
                        labels={"target": t.label, "kind": t.kind, "trial": trial},
                    )  # fmt: skip
                    jobs.append(Job(_job_id(t, planner, trial), spec.to_json()))
    return jobs


def trial_rows(cfg: GoalsConfig, plan: Sequence[dict], by_id: Mapping[str, Any]) -> list[dict]:
    """One row per task x target x planner x trial (columns :data:`COLUMNS`).

    A target without a goal and a job that failed (its worker raised) give unsuccessful rows
    whose ``exec_reason`` says why.
    """
    rows = []
    for item in plan:
        for t, g in zip(item["targets"], item["goals"], strict=True):
            for planner in cfg.planners:
                for trial in range(cfg.trials):
                    row = dict.fromkeys(COLUMNS)
                    row.update(
                        task=t.task, target=t.label, kind=t.kind, planner=planner, trial=trial,
                        parameter=t.parameter, value=t.value, seed=cfg.seed + trial,
                        goal_status=g["status"], goal_error_mm=g["error_mm"],
                        success=False, executable=False, n_samples=0, n_invalid=0,
                        planning_time_s=0.0,
                    )  # fmt: skip
                    jr = by_id.get(_job_id(t, planner, trial))
                    if g["status"] != "ok":
                        row["exec_reason"] = f"no goal: {g['message']}"
                    elif jr is None or not jr.ok:
                        err = "not run" if jr is None else (jr.error or "failed").strip()
                        row["exec_reason"] = "trial failed: " + err.splitlines()[-1][:200]
                    else:
                        r = jr.record
                        for k in ("success", "executable", "task_error_mm", "n_samples",
                                  "n_invalid", "planning_time_s", "exec_reason", "end_support",
                                  "path_length", "tree_size", "iterations"):  # fmt: skip
                            row[k] = r.get(k)
                    rows.append(row)
    return rows


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def to_csv(rows: Sequence[Mapping], columns: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in columns])
    return buf.getvalue()


def summarise(rows: Sequence[Mapping]) -> list[dict]:
    """Per task x target x planner: success and executable rates, median physical error.

    The median error is over the executable trials (those that ran start to goal); also given
    over every executed path (``median_error_all_mm``: a path that failed on the way still ends
    somewhere).
    """
    groups: dict[tuple, list[Mapping]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["target"], r["planner"]), []).append(r)
    out = []
    for (task, target, planner), rs in groups.items():
        ok = [r["task_error_mm"] for r in rs if r["executable"] and r["task_error_mm"] is not None]
        ran = [r["task_error_mm"] for r in rs if r["task_error_mm"] is not None]
        out.append({
            "task": task, "target": target, "planner": planner, "kind": rs[0]["kind"],
            "value": rs[0]["value"], "goal_status": rs[0]["goal_status"], "n": len(rs),
            "n_success": sum(bool(r["success"]) for r in rs),
            "n_executable": sum(bool(r["executable"]) for r in rs),
            "median_error_mm": float(np.median(ok)) if ok else None,
            "median_error_all_mm": float(np.median(ran)) if ran else None,
            "median_samples": float(np.median([r["n_samples"] for r in rs])),
        })  # fmt: skip
    return out


def _ref(item, t) -> str:
    ref = item.get("references", {}).get(t.label)
    if ref is None:
        return "–"
    err = _num(ref["task_error_mm"])
    return err if ref["executable"] else f"{err} ({ref['reason']})"


def _num(v, nd=1) -> str:
    return "–" if v is None else f"{v:.{nd}f}"


def _mean_samples(rows, task: str, kind: str, planner: str) -> float | None:
    """The mean sample count of a planner's trials that ran (a goal, no failure), or None."""
    ran = [
        r["n_samples"]
        for r in rows
        if (r["task"], r["kind"], r["planner"]) == (task, kind, planner)
        and r["goal_status"] == "ok"
        and not str(r["exec_reason"] or "").startswith("trial failed")
    ]
    return float(np.mean(ran)) if ran else None


def report_markdown(cfg: GoalsConfig, plan, summary, rows, times: Mapping[str, float]) -> str:
    """The report: design, per-target goal status, and per kind and planner the rates (and
    the mean samples against the baseline planner's)."""
    from .planner_choice import check_records_planners

    check_records_planners(rows, cfg.planners, "the goals report")
    lines = [
        "# Generalisation to held-out goals (`mrrt goals`)",
        "",
        f"Tasks {', '.join(cfg.tasks)}; planners {', '.join(cfg.planners)} (baseline "
        f"{cfg.baseline}); {cfg.trials} trials per target and planner "
        f"(seeds {cfg.seed}..{cfg.seed + cfg.trials - 1}); planner settings "
        f"`{json.dumps(cfg.settings.to_json())}`; execution `{json.dumps(dict(cfg.execution))}` "
        "(empty: ExecutionConfig defaults).",
        "",
        "Each task's manifold is trained on its demonstration family minus the held-out values; "
        "a held-out demonstration's final swing-sole position (stance frame, kinematics) is the "
        "target; the goal configuration is solved on the learned manifold and given to every "
        "planner; every found path is executed as one continuous motion and the physical "
        "foot error at its end is measured. `executable` = the continuous execution passed "
        "start to goal (with the task's end support); the error medians are over the "
        "executable trials.",
        "",
        "## Targets and goals",
        "",
        "| task | target | kind | trained range [mm] | target (x, y, z) [mm] | goal solver | "
        "goal error [mm] | off manifold [rad] | demonstration executed: error [mm] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for item in plan:
        for t, g in zip(item["targets"], item["goals"], strict=True):
            pos = ", ".join(f"{1e3 * v:.1f}" for v in t.position)
            rng = f"{1e3 * t.train_range[0]:g}–{1e3 * t.train_range[1]:g}"
            lines.append(
                f"| {t.task} | {t.label} | {t.kind} | {rng} | ({pos}) | {g['message']} | "
                f"{g['error_mm']:.2f} | {g['off_manifold']:.3f} | {_ref(item, t)} |"
            )
    lines += [
        "",
        "## Per target",
        "",
        "| task | target | kind | planner | success | executable | median error [mm] "
        "| median error, every executed path [mm] | median samples |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        lines.append(
            f"| {s['task']} | {s['target']} | {s['kind']} | {s['planner']} | "
            f"{s['n_success']}/{s['n']} | {s['n_executable']}/{s['n']} | "
            f"{_num(s['median_error_mm'])} | {_num(s['median_error_all_mm'])} | "
            f"{s['median_samples']:.0f} |"
        )
    lines += [
        "",
        "## Per task and kind",
        "",
        f"| task | kind | planner | success | executable | median error [mm] "
        f"| mean samples | samples / {cfg.baseline}'s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for task in cfg.tasks:
        for kind in KINDS:
            base = _mean_samples(rows, task, kind, cfg.baseline)
            for planner in cfg.planners:
                rs = [
                    r for r in rows if (r["task"], r["kind"], r["planner"]) == (task, kind, planner)
                ]
                if not rs:
                    continue
                ok = [r["task_error_mm"] for r in rs if r["executable"]]
                ok = [e for e in ok if e is not None]
                mean = _mean_samples(rows, task, kind, planner)
                ratio = None if mean is None or not base else mean / base
                lines.append(
                    f"| {task} | {kind} | {planner} | {sum(bool(r['success']) for r in rs)}/"
                    f"{len(rs)} | {sum(bool(r['executable']) for r in rs)}/{len(rs)} | "
                    f"{_num(float(np.median(ok)) if ok else None)} | {_num(mean)} | "
                    f"{_num(ratio, 2)} |"
                )
    lines += [
        "",
        "![success, executable rate and physical error against the target](goals.png)",
        "",
        "Times: " + ", ".join(f"{k} {v:.0f} s" for k, v in times.items()) + ".",
        "",
    ]
    return "\n".join(lines)


def plot(summary: Sequence[Mapping], cfg: GoalsConfig, path, rows: Sequence[Mapping] = ()) -> None:
    """goals.png: per task (rows of panels) the success rate, the executable rate and the
    physical error (median line, every executable trial a dot) against the target parameter,
    one colour per planner; filled markers interpolation, open markers extrapolation; grey
    lines the family's values. A target without a goal shows rates 0 and no error. Lateral
    targets are in the report's tables, not here."""
    from matplotlib.figure import Figure  # no pyplot: no backend, no global figure list

    colours = {"cRRT": "tab:orange", "mRRT": "tab:blue"}
    fig = Figure(figsize=(13, 3.2 * len(cfg.tasks)))
    axes = fig.subplots(len(cfg.tasks), 3, squeeze=False)
    for row, task in zip(axes, cfg.tasks, strict=True):
        for k, planner in enumerate(cfg.planners):
            ss = sorted((s for s in summary if (s["task"], s["planner"]) == (task, planner)
                         and s["kind"] != "lateral"), key=lambda s: s["value"])  # fmt: skip
            c = colours.get(planner, f"C{k + 2}")
            x = np.array([1e3 * s["value"] for s in ss])
            ys = (
                [s["n_success"] / s["n"] for s in ss],
                [s["n_executable"] / s["n"] for s in ss],
                [np.nan if s["median_error_mm"] is None else s["median_error_mm"] for s in ss],
            )
            interp = np.array([s["kind"] == "interpolation" for s in ss], bool)
            jitter = 0.15 * (k - (len(cfg.planners) - 1) / 2)  # planners side by side
            for ax, y in zip(row, ys, strict=True):
                y = np.asarray(y, float)
                ax.plot(x + jitter, y, "-", color=c, label=planner)
                ax.plot(x[interp] + jitter, y[interp], "o", color=c)
                ax.plot(x[~interp] + jitter, y[~interp], "o", mfc="white", color=c)
            pts = [(1e3 * r["value"] + jitter, r["task_error_mm"]) for r in rows
                   if (r["task"], r["planner"]) == (task, planner) and r["executable"]
                   and r["task_error_mm"] is not None and r["kind"] != "lateral"]  # fmt: skip
            if pts:
                px, py = zip(*pts, strict=True)
                row[2].plot(px, py, ".", color=c, alpha=0.35, ms=4)
        for ax, ylabel in zip(row, ("success rate", "executable rate", "physical error [mm]"),
                              strict=True):  # fmt: skip
            for v in load_family(task).parameters:
                ax.axvline(1e3 * v, color="0.88", lw=0.8, zorder=0)
            ax.set_xlabel(f"{task}: {TARGETS[task].parameter} [mm]")
            ax.set_ylabel(ylabel)
            if ylabel.endswith("rate"):
                ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
        row[0].legend(title="filled: interp., open: extrap.", fontsize=8, title_fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def prepare(cfg: GoalsConfig, cache_dir, robot, evaluator) -> list[dict]:
    """Per task: the training split, its setup (model trained or loaded), targets and goals."""
    solver = cfg.solver_config()
    plan = []
    for task in cfg.tasks:
        for split in cfg.splits(task):
            train, targets = make_targets(task, split, robot)
            setup = prepare_task(
                family_task(task),
                cache_dir,
                robot=robot,
                bound_margin=cfg.bound_margin,
                bound_floor=cfg.bound_floor,
                trajectories=train,
            )
            goals = [_goal_json(g) for g in solve_goals(setup, targets, robot, evaluator, solver)]
            refs = {
                t.label: demonstration_reference(robot, t, evaluator, cfg.execution)
                for t in targets
            }
            plan.append({"setup": setup, "train": train, "targets": targets, "goals": goals,
                         "references": refs})  # fmt: skip
        if cfg.lateral:  # the whole family's manifold; no demonstration to compare with
            targets = lateral_targets(task, cfg.lateral, robot)
            setup = prepare_task(
                family_task(task),
                cache_dir,
                robot=robot,
                bound_margin=cfg.bound_margin,
                bound_floor=cfg.bound_floor,
            )
            goals = [_goal_json(g) for g in solve_goals(setup, targets, robot, evaluator, solver)]
            train = list(range(len(load_family(task).trajectories)))
            plan.append({"setup": setup, "train": train, "targets": targets, "goals": goals,
                         "references": {}})  # fmt: skip
    return plan


def run(cfg: GoalsConfig, out, runner) -> dict:
    """Run the experiment into a :class:`robots.runner.ResultSet` (committed at the end).

    Args:
        cfg: the experiment.
        out: an open :class:`robots.runner.ResultSet`.
        runner: a :class:`robots.runner.RunnerConfig` (its ``records_path`` the set's).

    Returns:
        ``{"plan", "rows", "summary", "times", "out"}``.
    """
    from ..runner import run_jobs

    t0 = time.perf_counter()
    drivers = {task_driver(t).name: task_driver(t) for t in cfg.tasks}
    if len(drivers) != 1:
        raise RobotError(f"the goals experiment runs one robot's tasks; got {sorted(drivers)}")
    drv = drivers.popitem()[1]
    robot = drv.load()
    evaluator = drv.evaluator(robot, cfg.tasks[0], {"nthread": 1})
    try:
        plan = prepare(cfg, Path(out.work) / "models", robot, evaluator)
    finally:
        evaluator.close()
    t_prep = time.perf_counter() - t0
    jobs = build_jobs(cfg, plan)
    summary_run = run_jobs(jobs, TrialWorker, runner, context={"rollout": {"nthread": 1}})
    t_trials = time.perf_counter() - t0 - t_prep
    rows = trial_rows(cfg, plan, summary_run.by_id())
    summary = summarise(rows)
    out.write_text("trials.csv", to_csv(rows, COLUMNS))
    target_rows = [
        {**asdict(t), "position": None, "x_mm": 1e3 * t.position[0], "y_mm": 1e3 * t.position[1],
         "z_mm": 1e3 * t.position[2], **{f"goal_{k}": v for k, v in g.items()
                                         if k in ("status", "message", "error_mm", "off_manifold")}}
        for it in plan for t, g in zip(it["targets"], it["goals"], strict=True)
    ]  # fmt: skip
    tcols = ("task", "label", "kind", "parameter", "value", "index", "x_mm", "y_mm", "z_mm",
             "goal_status", "goal_message", "goal_error_mm", "goal_off_manifold")  # fmt: skip
    out.write_text("targets.csv", to_csv(target_rows, tcols))
    out.write_json(
        "goals.json",
        {
            "config": {
                "tasks": list(cfg.tasks), "trials": cfg.trials, "seed": cfg.seed,
                "planners": list(cfg.planners), "baseline": cfg.baseline,
                "holdout": {t: list(cfg.held_out(t)) for t in cfg.tasks},
                "leave_one_out": cfg.leave_one_out,
                "settings": cfg.settings.to_json(), "execution": dict(cfg.execution),
                "solver": asdict(cfg.solver_config()),
            },
            "splits": [
                {"task": it["setup"].task, "train": it["train"],
                 "setup": it["setup"].to_json(),
                 "targets": [{**asdict(t), "goal": g,
                              "demonstration": it["references"].get(t.label)} for t, g in
                             zip(it["targets"], it["goals"], strict=True)]}
                for it in plan
            ],
            "summary": summary,
        },
    )  # fmt: skip
    plot(summary, cfg, out.path("goals.png"), rows)
    times = {
        "preparation (training, goals)": t_prep,
        "trials": t_trials,
        "total": time.perf_counter() - t0,
    }
    out.write_text("summary.csv", to_csv(summary, tuple(summary[0]) if summary else ("task",)))
    report = report_markdown(cfg, plan, summary, rows, times)
    path = out.commit(report)
    return {"plan": plan, "rows": rows, "summary": summary, "times": times, "out": path,
            "n_failed": summary_run.n_failed}  # fmt: skip


# ------------------------------------------------------------------------------ command line


def config_from_args(args: argparse.Namespace) -> GoalsConfig:
    """The :class:`GoalsConfig` of parsed flags."""
    kw: dict[str, Any] = {} if args.seed is None else {"seed": args.seed}
    settings = PlannerSettings()
    if args.quick:
        kw.update(trials=2, holdout=dict(QUICK_HOLDOUT), lateral=QUICK_LATERAL)
        settings = replace(settings, max_iterations=1000)
    if args.no_lateral:
        kw["lateral"] = ()
    if args.max_iterations is not None:
        settings = replace(settings, max_iterations=args.max_iterations)
    if args.trials is not None:
        kw["trials"] = args.trials
    if args.tasks:
        kw["tasks"] = tuple(dict.fromkeys(args.tasks))
    if args.together:
        kw["leave_one_out"] = False
    if args.holdout:
        kw["holdout"] = {**kw.get("holdout", HOLDOUT), **dict(args.holdout)}
    if args.planners:
        kw["planners"] = tuple(args.planners)
    if args.baseline is not None:
        kw["baseline"] = args.baseline
    return GoalsConfig(settings=settings, **kw)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mrrt goals",
        description="Plan the planners (default cRRT and mRRT) to held-out task-space targets "
        "of each task's demonstration family; execute and measure the physical foot error.",
    )
    add_arguments(p)
    return p


def main(args: argparse.Namespace | Sequence[str] | None = None) -> int:
    """Run ``mrrt goals``; returns the exit status (2: bad arguments or output folder, before
    any work; 128 + signal: interrupted, resumable with ``--resume``; 1: some trials failed)."""
    from ..runner import ResultSet, RunInterrupted

    if not isinstance(args, argparse.Namespace):
        try:
            args = parser().parse_args(None if args is None else list(args))
        except SystemExit as e:  # --help (0) or a bad argument, its line already printed (2)
            return e.code if isinstance(e.code, int) else 2
    try:
        cfg = config_from_args(args)
        cli_common.runner_config(args, Path("records.jsonl"))  # flags checked before any work
        out = ResultSet(args.out)
    except (RobotError, argparse.ArgumentTypeError) as e:
        print(f"mrrt goals: error: {e}", file=sys.stderr)
        return 2
    runner = cli_common.runner_config(args, out.records_path)
    print(
        f"goals: tasks {', '.join(cfg.tasks)}; {cfg.trials} trials per target and planner; "
        f"{args.workers} {args.runner} workers -> {out.out}",
        file=sys.stderr,
    )
    with out:
        try:
            res = run(cfg, out, runner)
        except RunInterrupted as e:
            print(f"mrrt goals: interrupted; rerun with --resume ({e})", file=sys.stderr)
            return e.exit_code
    print((Path(res["out"]) / "report.md").read_text())
    print(f"done in {res['times']['total'] / 60:.1f} min -> {res['out']}", file=sys.stderr)
    return 1 if res["n_failed"] else 0


__all__ = [
    "GoalsConfig",
    "Target",
    "HOLDOUT",
    "QUICK_HOLDOUT",
    "LATERAL",
    "lateral_targets",
    "COLUMNS",
    "family_split",
    "make_targets",
    "family_task",
    "prepare",
    "build_jobs",
    "trial_rows",
    "summarise",
    "run",
    "add_arguments",
    "config_from_args",
    "main",
]


if __name__ == "__main__":
    sys.exit(main())
