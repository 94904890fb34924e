"""The results folder of a Table 1 run: trial records, the table beside the paper's, charts,
filmstrips and a report that says whether our direction agrees with the paper's."""

from __future__ import annotations

import csv
import io
import json
import platform
from pathlib import Path

import numpy as np

from .config import METRIC_LABELS, PAPER_TABLE1, ExperimentConfig
from .planner_choice import DEFAULT_PLANNERS, check_records_planners
from .state_trial import is_state_planner

PAPER_COLUMN = {"cRRT": 0, "mRRT": 1}
"""Each planner the paper has -> its column in :data:`robots.experiments.config.PAPER_TABLE1`
(any other planner has no paper values)."""

COLOURS = ("tab:gray", "tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")
"""Bar colours of the planners, in column order (repeated beyond six)."""


def _stats(records: list[dict], task: str, planner: str, metric: str) -> tuple[float, float, int]:
    vals = [
        r[metric] for r in records if r["task"] == task and r["planner"] == planner and r["success"]
    ]
    if not vals:
        return float("nan"), float("nan"), 0
    return float(np.mean(vals)), float(np.std(vals)), len(vals)


def _fmt(v: float, metric: str) -> str:
    return f"{v:.4f}" if metric == "smoothness" else f"{v:.1f}"


def _paper(metric: str, task: str, planner: str) -> float | None:
    """The paper's value of a metric for a task and planner, or None (a task or a planner
    that the paper does not have)."""
    v = PAPER_TABLE1.get(metric, {}).get(task)
    k = PAPER_COLUMN.get(planner)
    return None if v is None or k is None else v[k]


QUANTITY_LABELS = {"_deg": "[deg]", "_mm": "[mm]", "_rad": "[rad]", "_m": "[m]"}
"""Units of a violation quantity, from its name's suffix ("tilt_deg": degrees)."""


def quantity_label(q: str) -> str:
    """A violation quantity's name for a table row: "tilt_deg" -> "tilt [deg]"."""
    for suffix, unit in QUANTITY_LABELS.items():
        if q.endswith(suffix):
            return f"{q[: -len(suffix)].replace('_', ' ')} {unit}"
    return q.replace("_", " ")


def violation_rows(
    records: list[dict], tasks: tuple[str, ...], planners: tuple[str, ...], setups: dict | None
) -> list[str]:
    """The rows of the known-constraint violation (tasks whose robot measures one): per
    quantity, the largest along any found path and the mean over paths of each path's mean,
    the demonstrations' own in the row label; the largest relative to the demonstrations'
    largest; and the same largest along the executed (measured) motions. Empty when no record
    carries a violation."""
    if not any("violation" in r for r in records):
        return []
    quantities = list(dict.fromkeys(
        q for r in records if r.get("violation") for q in r["violation"]))  # fmt: skip
    demo = {t: (setups or {}).get(t, {}).get("demo_violation") or {} for t in tasks}

    def cells(fn) -> str:
        out = []
        for t in tasks:
            for p in planners:
                rs = [r for r in records if r["task"] == t and r["planner"] == p]
                v = fn(t, rs)
                out.append("n/a" if v is None else f"{v:.3g}")
        return " | ".join(out)

    def largest(q, key="violation"):
        def fn(t, rs):
            vs = [r[key][q]["max"] for r in rs if r.get(key) and q in r[key]]
            return max(vs) if vs else None
        return fn

    def mean(q):
        def fn(t, rs):
            vs = [r["violation"][q]["mean"] for r in rs if r.get("violation") and q in r["violation"]]
            return float(np.mean(vs)) if vs else None
        return fn

    def ratio(q):
        def fn(t, rs):
            m, d = largest(q)(t, rs), demo[t].get(q, {}).get("max")
            return None if m is None or not d else m / d
        return fn

    lines = []
    for q in quantities:
        label = quantity_label(q)
        ds = "; ".join(f"{t} {demo[t][q]['max']:.3g}" for t in tasks if q in demo[t])
        dm = "; ".join(f"{t} {demo[t][q]['mean']:.3g}" for t in tasks if q in demo[t])
        lines.append(f"| Largest {label} along paths (demonstrations: {ds or 'n/a'}) | "
                     + cells(largest(q)) + " |")  # fmt: skip
        lines.append(f"| Mean {label} along paths (demonstrations: {dm or 'n/a'}) | "
                     + cells(mean(q)) + " |")  # fmt: skip
        lines.append(f"| Largest {label} / the demonstrations' largest | " + cells(ratio(q)) + " |")
        if any(r.get("exec_violation") for r in records):
            lines.append(f"| Largest {label} along executed motions | "
                         + cells(largest(q, "exec_violation")) + " |")  # fmt: skip
    return lines


EXEC_ROW = "Executes start to goal as one motion"
ERROR_ROW = "Physical end error [mm] (median)"
TIME_ROW = "Planning time [s]"
DURATION_ROW = "Motion duration [s]"
"""The row of the executed motions' mean duration (shown when a stateful planner runs)."""


def _paper_tasks() -> str:
    """The tasks of the paper's Table 1, as a list in words."""
    return ", ".join(PAPER_TABLE1["path_length"])


def demonstration_duration(setup: dict) -> float | None:
    """The duration of a task's first (training) demonstration [s], from its setup as JSON;
    None where its demonstrations cannot be read again (a task built in memory)."""
    from ..demonstrations import as_task
    from ..exceptions import RobotError

    if not setup.get("source"):
        return None
    try:  # a task file moved or damaged since the run started must not cost the report
        demos = as_task(setup["source"]).demonstrations
    except (OSError, RobotError, ValueError):  # the duration is a label, not worth the report
        return None
    first = (setup.get("trajectories") or [0])[0]
    return (len(demos.trajectories[first]) - 1) * float(demos.dt)


def motion_durations(records: list[dict], tasks, planners, setups: dict, execution=None) -> dict:
    """{(task, planner): mean "motion duration [s]" over its successful trials, or None}
    (:func:`robots.experiments.phase.motion_duration`: a stateful record's segments x segment
    time; a quasi-static record's path timed for execution as ``execution`` (default
    :class:`~robots.sim.ExecutionConfig`) times it, the final hold excluded). A quasi-static
    record of a robot without a stateful evaluator has none (None)."""
    from ..registry import registry
    from .phase import motion_duration

    reg, robots, out = registry(), {}, {}
    for t in tasks:
        drv = reg.driver(setups[t].get("robot"))
        for p in planners:
            vals = []
            for r in records:
                if r["task"] != t or r["planner"] != p or not r["success"]:
                    continue
                if r.get("motion_duration_s") is None and not callable(
                        getattr(drv, "stateful_evaluator", None)):  # fmt: skip
                    continue
                if r.get("motion_duration_s") is None and drv.name not in robots:
                    robots[drv.name] = drv.load()
                vals.append(motion_duration(r, robots.get(drv.name), execution))
            out[(t, p)] = float(np.mean(vals)) if vals else None
    return out


def table_markdown(
    records: list[dict],
    tasks: tuple[str, ...],
    planners: tuple[str, ...] = DEFAULT_PLANNERS,
    setups: dict | None = None,
    failures: list[dict] | tuple = (),
    durations: dict | None = None,
) -> str:
    """The layout of seed Table 1, one column per task and planner (in ``planners``' order):
    our mean +- std over successful trials, the paper's value in brackets where the paper has
    the task and the planner (not for ``walk``, a user's task or a planner such as cRRT-Connect).

    Below the paper's rows: successful trials; how many trials' paths executed start to goal
    as one continuous motion (a trial without a path counts as not executed) and the median
    physical end error of the swing foot over every found path, whether or not its execution
    passed [mm] (rows the paper does not have; shown when the records carry an execution); the
    known-constraint violation rows (:func:`violation_rows`; ``setups``: the results' setups as
    JSON, for the demonstrations' own); and the mean planning time. ``failures``: trials whose
    worker raised (``{"task", "planner", ...}``), counted in the successful-trials row.
    ``durations``: :func:`motion_durations`, shown as the "motion duration [s]" row (the
    demonstrations' own durations in its label, from ``setups``); None: no such row.

    Raises:
        RobotError: a record of a planner not in ``planners`` (it would vanish from the table).
    """
    check_records_planners(records, planners, "the table")
    head = "| Task | " + " | ".join(f"{t} {p}" for t in tasks for p in planners) + " |"
    lines = [head, "|---|" + "---|" * (len(planners) * len(tasks))]
    for metric, label in METRIC_LABELS.items():
        cells = []
        for t in tasks:
            for p in planners:
                mean, std, n = _stats(records, t, p, metric)
                paper = _paper(metric, t, p)
                ours = "n/a" if n == 0 else f"{_fmt(mean, metric)} ± {_fmt(std, metric)}"
                cells.append(ours if paper is None else f"{ours} ({_fmt(paper, metric)})")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    succ, execd, err = [], [], []
    for t in tasks:
        for p in planners:
            rs = [r for r in records if r["task"] == t and r["planner"] == p]
            nf = sum(f["task"] == t and f["planner"] == p for f in failures)
            failed = f" ({nf} failed)" if nf else ""
            succ.append(f"{sum(r['success'] for r in rs)}/{len(rs) + nf}{failed}")
            execd.append(f"{sum(bool(r.get('executable')) for r in rs)}/{len(rs)}")
            e = [r["task_error_mm"] for r in rs if r.get("task_error_mm") is not None]
            err.append("n/a" if not e else f"{np.median(e):.1f}")
    lines.append("| Successful trials | " + " | ".join(succ) + " |")
    if any("executable" in r for r in records):
        lines.append(f"| {EXEC_ROW} | " + " | ".join(execd) + " |")
        lines.append(f"| {ERROR_ROW} | " + " | ".join(err) + " |")
    if durations is not None:
        demo = [(t, demonstration_duration((setups or {}).get(t, {}))) for t in tasks]
        demo = "; ".join(f"{t} {d:.2f}" for t, d in demo if d is not None) or "n/a"
        cells = [durations.get((t, p)) for t in tasks for p in planners]
        lines.append(f"| {DURATION_ROW} (mean; demonstrations: {demo}) | "
                     + " | ".join("n/a" if v is None else f"{v:.2f}" for v in cells) + " |")
    lines += violation_rows(records, tasks, planners, setups)
    wall = []
    for t in tasks:
        for p in planners:
            rs = [_planning_time(r) for r in records if r["task"] == t and r["planner"] == p]
            wall.append(f"{np.mean(rs):.1f}" if rs else "n/a")
    lines.append(f"| {TIME_ROW} | " + " | ".join(wall) + " |")
    return "\n".join(lines)


def _planning_time(r: dict) -> float:
    return r["planning_time_s"] if "planning_time_s" in r else r["wall_time_s"]


def relative_changes(
    records: list[dict], tasks: tuple[str, ...], baseline: str = "cRRT", planner: str = "mRRT"
) -> dict:
    """``planner`` versus ``baseline`` (default mRRT versus cRRT), per task and pooled as the
    paper pools them (sums over tasks); the paper's pooled values over the tasks it has (None
    if none, or if the paper has not both planners)."""
    out = {"per_task": {}, "pooled": {}, "paper_pooled": {}}
    for metric in ("n_invalid", "n_samples", "path_length", "tree_size"):
        ours_c = ours_m = paper_c = paper_m = 0.0
        for t in tasks:
            c = _stats(records, t, baseline, metric)[0]
            m = _stats(records, t, planner, metric)[0]
            out["per_task"].setdefault(t, {})[metric] = (m - c) / c if c else float("nan")
            ours_c, ours_m = ours_c + c, ours_m + m
            pc, pm = _paper(metric, t, baseline), _paper(metric, t, planner)
            if pc is not None and pm is not None:
                paper_c, paper_m = paper_c + pc, paper_m + pm
        out["pooled"][metric] = ours_m / ours_c if ours_c else float("nan")
        out["paper_pooled"][metric] = paper_m / paper_c if paper_c else None
    return out


def bar_chart(
    records: list[dict],
    tasks: tuple[str, ...],
    path: Path,
    planners: tuple[str, ...] = DEFAULT_PLANNERS,
) -> None:
    """Grouped bars (mean, std error bars) per metric and planner, the paper's values as black
    ticks where it has them."""
    from matplotlib.figure import Figure  # no pyplot: no backend, no global figure list

    fig = Figure(figsize=(4 * len(METRIC_LABELS), 3.6))
    axes = fig.subplots(1, len(METRIC_LABELS))
    x = np.arange(len(tasks))
    for ax, (metric, label) in zip(axes, METRIC_LABELS.items(), strict=True):
        width = 0.76 / len(planners)
        for k, p in enumerate(planners):
            stats = [_stats(records, t, p, metric) for t in tasks]
            means, stds = [s[0] for s in stats], [s[1] for s in stats]
            at = x + (k - (len(planners) - 1) / 2) * width
            colour = COLOURS[k % len(COLOURS)]
            ax.bar(at, means, width, yerr=stds, capsize=3, color=colour, label=p)
            paper = [_paper(metric, t, p) for t in tasks]
            paper = [np.nan if v is None else v for v in paper]
            ax.plot(at, paper, "k_", ms=14, mew=2, label="paper" if k == 0 else None)
        ax.set_xticks(x, tasks)
        ax.set_title(label, fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def render_executions(
    records: list[dict], tasks: tuple[str, ...], cfg: ExperimentConfig, setups: dict, path_for
) -> dict[str, str]:
    """A filmstrip PNG and a GIF of the continuous execution of the first successful mRRT path
    of each task (the recorded physical motion, not the planned vertices).

    Args:
        path_for: file name -> path to write (e.g. :meth:`robots.runner.ResultSet.path`).

    Returns:
        {task: filmstrip file name}. Tasks of a fixed-base robot are not rendered (the renderer
        and the physical execution record are the floating-base robots').
    """
    from ..registry import registry
    from ..render import Renderer, render_execution
    from ..sim import ExecutionConfig, RolloutEvaluator, execute

    reg = registry()
    floating = [t for t in tasks if not reg.driver(setups[t].get("robot")).fixed_base]
    made: dict[str, str] = {}
    if not floating:
        return made
    robots = {setups[t].get("robot") for t in floating}
    if len(robots) > 1:
        raise RuntimeError(f"rendering one floating-base robot at a time; got {sorted(robots)}")
    robot = reg.driver(robots.pop()).load()
    renderer = Renderer(robot, width=240, height=240)
    ev = RolloutEvaluator(robot, cfg.rollout)
    try:
        for t in floating:
            rec = next(
                (r for r in records if r["task"] == t and r["planner"] == "mRRT" and r["success"]),
                None,
            )
            if rec is None:
                continue
            s = setups[t]
            res = execute(robot, np.array(rec["path"]), cfg.execution or ExecutionConfig(), ev,
                          stance=s["stance"], end_support=s["end_support"])  # fmt: skip
            png, gif = f"filmstrip_{t}.png", f"mrrt_{t}.gif"
            render_execution(robot, res, path_for(png), path_for(gif), n_frames=6,
                             renderer=renderer)  # fmt: skip
            made[t] = png
    finally:
        renderer.close()
        close = getattr(ev, "close", None)
        if close is not None:
            close()
    return made


MEASURES = ("violation", "exec_violation")
"""Record fields {quantity: {"max", "mean"}} that the CSV spreads over columns
``<field>_<quantity>_<max|mean>``."""


def _csv_row(r: dict) -> dict:
    out = {k: v for k, v in r.items()
           if k not in ("path", "invalid_reasons", "goal", "settings", *MEASURES)}  # fmt: skip
    for m in MEASURES:
        for q, d in (r.get(m) or {}).items():
            out.update({f"{m}_{q}_{stat}": v for stat, v in d.items()})
    return out


def trials_csv(records: list[dict]) -> str:
    """One row per trial: every scalar field (the columns of every record, in first-seen
    order; empty where a record lacks one), the violation measures spread over columns,
    ``invalid_reasons`` as JSON (no path)."""
    rows = [_csv_row(r) for r in records]
    fields = list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields + ["invalid_reasons"], lineterminator="\n")
    w.writeheader()
    for r, row in zip(records, rows, strict=True):
        w.writerow({**{k: row.get(k) for k in fields},
                    "invalid_reasons": json.dumps(r["invalid_reasons"])})  # fmt: skip
    return buf.getvalue()


def write_set(results: dict, cfg: ExperimentConfig, rs, t0: float | None = None) -> Path:
    """Write the results into a :class:`robots.runner.ResultSet` and commit it (report last).

    Args:
        results: from :func:`robots.experiments.table1.run` (``config``, ``setups``,
            ``records``, ``prepare_time_s``; ``total_time_s`` is filled in here from ``t0``).
        cfg: the experiment's settings.
        rs: the open result set.
        t0: ``time.perf_counter()`` at the run's start, for the total time.

    Returns:
        The report's path in the committed folder.
    """
    import time

    records = results["records"]
    tasks = tuple(results["setups"])
    rs.write_text("trials.csv", trials_csv(records))
    planners = cfg.planners
    failures = results.get("failures") or []
    durations = None
    if any(is_state_planner(p) for p in planners):
        durations = motion_durations(records, tasks, planners, results["setups"], cfg.execution)
    table = table_markdown(records, tasks, planners, results["setups"], failures, durations)
    rs.write_text("table1.md", table + "\n")
    rel = {p: relative_changes(records, tasks, cfg.baseline, p) for p in planners if p != cfg.baseline}
    bar_chart(records, tasks, rs.path("bars.png"), planners)
    strips = (
        render_executions(records, tasks, cfg, results["setups"], rs.path) if cfg.render else {}
    )
    if t0 is not None:
        results["total_time_s"] = time.perf_counter() - t0
    rs.write_text("trials.json", json.dumps(results, indent=1))
    out = rs.commit(_report_text(results, cfg, table, rel, strips))
    return out / rs.report_name


def write(results: dict, cfg: ExperimentConfig) -> Path:
    """The report's path. :func:`robots.experiments.table1.run` already writes the folder; for
    results from elsewhere, write them as a new result set in ``cfg.out``."""
    if "report" in results:
        return Path(results["report"])
    from ..runner import ResultSet

    with ResultSet(cfg.out) as rs:
        return write_set(results, cfg, rs)


def _direction(ours: float, paper: float) -> str:
    if not np.isfinite(ours):
        return "could not be computed"
    same = (ours < 1) == (paper < 1)
    return "the same direction as the paper" if same else "**the opposite direction to the paper**"


def _findings(records: list[dict], cfg: ExperimentConfig) -> list[str]:
    """Data-driven remarks on where our numbers depart from the paper's, and why."""
    out = []
    m_invalid = sum(r["n_invalid"] for r in records if r["planner"] == "mRRT")
    c_invalid = sum(r["n_invalid"] for r in records if r["planner"] == "cRRT")
    if c_invalid and m_invalid <= 0.1 * c_invalid:
        out += [
            "",
            f"- mRRT had almost no invalid samples ({m_invalid} in all trials, against {c_invalid} for "
            "cRRT), where the paper's mRRT still had 74 to 112 per task. Every mRRT sample is a projection "
            "onto a manifold learned from demonstrations whose every transition passed the same evaluator, "
            "and each expansion moves one step dx (about one neighbour spacing) along it; in our MuJoCo model "
            "such on-manifold steps are nearly always stable. The paper's Webots evaluation, demonstrations "
            "and LSML code differ from ours (below). We report the difference and did not tune to close it.",
        ]
    fails = [r for r in records if not r["success"]]
    if fails:
        out += [
            "",
            "- Trials that did not reach the goal within the budget (left out of the means): "
            + ", ".join(
                f"{r['task']} {r['planner']} trial {r['trial']} ({r['iterations']} iterations)"
                for r in fails
            )
            + ".",
        ]
    rm = [r for r in records if r["planner"] == "mRRT"]
    rc = [r for r in records if r["planner"] == "cRRT"]
    if rm and rc:
        t_c = np.mean([_planning_time(r) for r in rc])
        t_m = np.mean([_planning_time(r) for r in rm])
        e_m = np.mean([r["evaluator_time_s"] / max(r["n_samples"], 1) for r in rm])
        it_m = np.mean(
            [(_planning_time(r) - r["evaluator_time_s"]) / max(r["iterations"], 1) for r in rm]
        )
        out += [
            "",
            f"- Planning time: mRRT takes {t_m / t_c:.1f}x cRRT's per run. Its planner overhead is "
            f"{it_m * 1e3:.1f} ms per iteration, against {e_m * 1e3:.1f} ms per MuJoCo expansion "
            "(see benchmarks/bench_planners.py).",
        ]
    if any("executable" in r for r in records):
        from ..registry import registry

        reg = registry()
        robots = dict.fromkeys(r.get("robot") for r in records)
        out += ["", "- Continuous execution (rows the paper does not have): every successful path "
                "was played from a static start as one motion. "
                + " ".join(reg.driver(n).execution_note for n in robots)]  # fmt: skip
        for p in cfg.planners:
            bad = [r for r in records if r["planner"] == p and r["success"] and not r["executable"]]
            if bad:
                why: dict = {}
                for r in bad:
                    why[r["exec_reason"]] = why.get(r["exec_reason"], 0) + 1
                out.append(f"  {p}: {len(bad)} found paths did not execute ("
                           + ", ".join(f"{k}: {v}" for k, v in why.items()) + ").")  # fmt: skip
    tasks = list(dict.fromkeys(r["task"] for r in records))
    if "walk" in tasks and "step" in tasks and {"cRRT", "mRRT"} <= set(cfg.planners):
        rel = relative_changes(records, ("step", "walk"))["per_task"]
        s_smp, w_smp = -rel["step"]["n_samples"], -rel["walk"]["n_samples"]
        s_inv, w_inv = -rel["step"]["n_invalid"], -rel["walk"]["n_invalid"]
        verdict = "larger" if (w_smp > s_smp and w_inv > s_inv) else "not larger on both"
        out += ["", f"- Long horizon: mRRT's saving in samples is {w_smp:.1%} on walk against "
                f"{s_smp:.1%} on step, in invalid samples {w_inv:.1%} against {s_inv:.1%}: "
                f"{verdict}, where the paper expects the advantage to grow with the task's "
                "extent."]  # fmt: skip
    return out


def state_planner_notes(planners) -> list[str]:
    """The report's section on what the paper has and does not have, for a run with the
    stateful planners."""
    state = [p for p in planners if is_state_planner(p)]
    paper = [p for p in planners if p in PAPER_COLUMN]
    return [
        "## What the paper has and does not have",
        "",
        "- The paper has the five metric rows (path length, samples, tree size, invalid "
        f"samples, smoothness) for cRRT and mRRT on {_paper_tasks()}: its values are in brackets"
        + (f" (here for {', '.join(paper)})." if paper else "; no planner of this run has any."),
        "- It has no row of successful trials, executions, physical end error, planning time "
        f"or \"{DURATION_ROW.lower()}\".",
        f"- It has no stateful planner ({', '.join(state)}): planning in phase space is its "
        "closing future work (\"augment the space with velocity and acceleration information\"; "
        "issue 24, docs/phase.md). Their cells have no paper values.",
        "- What a stateful planner's cells count: a vertex is the full MuJoCo state one segment "
        "(`segment_time_s` in the records) reached from its parent's state, with no re-placement and no "
        "settling; path length is vertices, tree size states, samples the evaluated segments "
        "plus the goal's holds and the one-segment goal connections, invalid samples the "
        "segments that failed a threshold (the quasi-static evaluator's, or a capture point "
        "outside the support at the segment's end).",
        "- Their goal is the quasi-static planners' (the same configuration, tolerance and "
        "end support), reached only if the robot then comes to rest in a 0.5 s hold. "
        "\"Executes\": the path's commands replayed as one continuous simulation from its "
        "root reproduce every vertex state bit for bit, and the hold passes; the end error is "
        "taken after that hold.",
        f"- \"{DURATION_ROW}\": a stateful path's segments x the segment time (the plan is "
        "the motion, the hold excluded); a quasi-static path's timing for execution "
        "(`robots.sim.time_path` with this run's execution settings, uncompensated, the "
        "final hold excluded). The label gives each task's demonstration duration.",
        "- Not in this table: the walk to a placement in the world (`benchmarks/bench_phase.py "
        "walk`) and the quasi-static paths played at the demonstration's speed "
        "(`bench_phase.py quasi`); docs/phase.md has both.",
    ]


def numerics_line(results: dict) -> str:
    """One line: the numerics mode and CPU of a run, and its models' tensor hashes."""
    n = results.get("numerics") or {}
    hashes = ", ".join(f"{k} `{v}`" for k, v in (results.get("model_sha256") or {}).items())
    return (
        f"Numerics: {n.get('mode', 'unknown')} (torchmanifold.numerics) on {n.get('cpu', 'unknown')} "
        f"({n.get('vendor', '?')}, {n.get('isa', '?')}); SHA-256 of the models' tensors: {hashes or 'n/a'}."
    )


def _report_text(results, cfg, table, rel, strips) -> str:
    """The report; ``rel`` holds :func:`relative_changes` of each planner but the baseline
    (``cfg.baseline``) against it."""
    records, planners = results["records"], cfg.planners
    base = cfg.baseline
    from ..registry import registry

    reg = registry()
    drivers = [reg.driver(n) for n in dict.fromkeys(
        s.get("robot") for s in results["setups"].values())]  # fmt: skip
    lines = [
        f"# Table 1 reproduction: {' versus '.join(planners)} on {' and '.join(d.description for d in drivers)}",
        "",
        f"{cfg.trials} seeded trials per task and planner; machine: {platform.processor() or platform.machine()}, "
        f"{results.get('runner', {}).get('workers', cfg.workers)} workers; total time {results['total_time_s'] / 60:.1f} min "
        f"(training and setup {results['prepare_time_s']:.1f} s).",
        "",
        numerics_line(results),
        "",
        "Cells: our mean ± standard deviation over successful trials (the paper's value in brackets).",
        "",
        table,
        "",
    ]
    for p, r in rel.items():
        inv, smp = r["pooled"]["n_invalid"], r["pooled"]["n_samples"]
        p_inv, p_smp = r["paper_pooled"]["n_invalid"], r["paper_pooled"]["n_samples"]
        if p_inv is not None:
            paper_note = ""
        elif {base, p} <= set(PAPER_COLUMN):
            paper_note = " The paper has none of these tasks, so no comparison."
        else:
            paper_note = f" The paper has no {' and no '.join(q for q in (base, p) if q not in PAPER_COLUMN)}."
        lines += [
            f"## {p} versus {base}",
            "",
            f"- Invalid samples, pooled over tasks as in the paper: {p} needs {inv:.1%} of {base}'s"
            + ("." if p_inv is None else f" (paper: {p_inv:.1%}), {_direction(inv, p_inv)}."),
            f"- Planning steps (samples), pooled: {p} needs {smp:.1%} of {base}'s, a change of {smp - 1:+.1%}"
            + ("." if p_smp is None else f" (paper: {p_smp - 1:+.1%}), {_direction(smp, p_smp)}."),
            "",
            f"The paper's pooled values are over the tasks it has ({_paper_tasks()})."
            + paper_note,
            "",
        ]
    failures = results.get("failures") or []
    if failures:
        lines += [f"## Failed trials ({len(failures)}: their worker raised; counted in the "
                  "successful-trials row, in no mean)", ""]  # fmt: skip
        for f in failures:
            last = (f["error"] or "failed").strip().splitlines()[-1][:200]
            lines.append(f"- {f['task']} {f['planner']} trial {f['trial']}: {last}")
        lines.append("")
    lines += _findings(records, cfg)
    if any(is_state_planner(p) for p in planners):
        lines += [""] + state_planner_notes(planners)
    for p, r in rel.items():
        lines += [""] + ([f"{p} versus {base}:", ""] if len(rel) > 1 else [])
        lines += [
            "| task | invalid samples | samples | path length | tree size |",
            "|---|---|---|---|---|",
        ]
        for t, d in r["per_task"].items():
            lines.append(
                f"| {t} | {d['n_invalid']:+.1%} | {d['n_samples']:+.1%} | {d['path_length']:+.1%} | {d['tree_size']:+.1%} |"
            )
    lines += ["", "## Setup per task", "", "| task | robot | query | step dx [rad] | tolerance | LSML held-out error | cached model |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for t, s in results["setups"].items():
        tr = s["training"]
        lines.append(
            f"| {t} | {s.get('robot')} | {s.get('query') or 'demonstrated ends'} | {s['step_size']:.4f} | {cfg.tolerance_steps * s['step_size']:.4f} | {tr['heldout_error']:.2e} | {tr['cached']} |"
        )
    reasons: dict = {}
    for r in records:
        for k, v in r["invalid_reasons"].items():
            reasons.setdefault(r["planner"], {}).setdefault(k, 0)
            reasons[r["planner"]][k] += v
    lines += ["", "## Why samples were invalid (all tasks and trials)", ""]
    for p, d in reasons.items():
        lines.append(
            f"- {p}: " + ", ".join(f"{k} {v}" for k, v in sorted(d.items(), key=lambda kv: -kv[1]))
        )
    lines += ["", "## How this run differs from the paper", ""]
    for d in drivers:
        lines += [f"- {note}" for note in d.report_notes(cfg)]
    lines += [
        f"- cRRT's metric uses norm {cfg.crrt_norm} so that its step dx has the length of mRRT's geodesic step; "
        "sampling box: the demonstrations' bounding box widened by "
        f"{cfg.bound_margin:.0%} of its extent (at least {cfg.bound_floor} rad) per side, within the joint limits.",
        "- Smoothness is the nRMSE of a cubic fit per joint normalised by the joint's range over the path; "
        "the paper does not give its normalisation, so only the comparison between planners carries over.",
        "",
        "## Figures",
        "",
        "![bars](bars.png)",
        "",
    ]
    for t, png in strips.items():
        lines += [
            f"mRRT path executed as one motion, {t} (trial {next(r['trial'] for r in records if r['task'] == t and r['planner'] == 'mRRT' and r['success'])}):",
            "",
            f"![{t}]({png})",
            "",
        ]
    return "\n".join(lines)
