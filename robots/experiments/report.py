"""The results folder of a Table 1 run: trial records, the table beside the paper's, charts,
filmstrips and a report that says whether our direction agrees with the paper's."""

from __future__ import annotations

import csv
import json
import platform
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .config import METRIC_LABELS, PAPER_TABLE1, ExperimentConfig

PLANNERS = ("cRRT", "mRRT")


def _stats(records: list[dict], task: str, planner: str, metric: str) -> tuple[float, float, int]:
    vals = [
        r[metric] for r in records if r["task"] == task and r["planner"] == planner and r["success"]
    ]
    if not vals:
        return float("nan"), float("nan"), 0
    return float(np.mean(vals)), float(np.std(vals)), len(vals)


def _fmt(v: float, metric: str) -> str:
    return f"{v:.4f}" if metric == "smoothness" else f"{v:.1f}"


def table_markdown(records: list[dict], tasks: tuple[str, ...]) -> str:
    """The layout of seed Table 1: our mean +- std over successful trials, the paper's value in
    brackets."""
    head = "| Task | " + " | ".join(f"{t} {p}" for t in tasks for p in PLANNERS) + " |"
    lines = [head, "|---|" + "---|" * (2 * len(tasks))]
    for metric, label in METRIC_LABELS.items():
        cells = []
        for t in tasks:
            for k, p in enumerate(PLANNERS):
                mean, std, n = _stats(records, t, p, metric)
                paper = PAPER_TABLE1[metric][t][k]
                ours = "n/a" if n == 0 else f"{_fmt(mean, metric)} ± {_fmt(std, metric)}"
                cells.append(f"{ours} ({_fmt(paper, metric)})")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    succ = []
    for t in tasks:
        for p in PLANNERS:
            rs = [r for r in records if r["task"] == t and r["planner"] == p]
            succ.append(f"{sum(r['success'] for r in rs)}/{len(rs)}")
    lines.append("| Successful trials | " + " | ".join(succ) + " |")
    wall = []
    for t in tasks:
        for p in PLANNERS:
            rs = [r["wall_time_s"] for r in records if r["task"] == t and r["planner"] == p]
            wall.append(f"{np.mean(rs):.1f}")
    lines.append("| Planning time [s] | " + " | ".join(wall) + " |")
    return "\n".join(lines)


def relative_changes(records: list[dict], tasks: tuple[str, ...]) -> dict:
    """mRRT versus cRRT, per task and pooled as the paper pools them (sums over tasks)."""
    out = {"per_task": {}, "pooled": {}, "paper_pooled": {}}
    for metric in ("n_invalid", "n_samples", "path_length", "tree_size"):
        ours_c = ours_m = paper_c = paper_m = 0.0
        for t in tasks:
            c, m = _stats(records, t, "cRRT", metric)[0], _stats(records, t, "mRRT", metric)[0]
            out["per_task"].setdefault(t, {})[metric] = (m - c) / c if c else float("nan")
            ours_c, ours_m = ours_c + c, ours_m + m
            pc, pm = PAPER_TABLE1[metric][t]
            paper_c, paper_m = paper_c + pc, paper_m + pm
        out["pooled"][metric] = ours_m / ours_c if ours_c else float("nan")
        out["paper_pooled"][metric] = paper_m / paper_c
    return out


def bar_chart(records: list[dict], tasks: tuple[str, ...], path: Path) -> None:
    """Grouped bars (mean, std error bars) per metric, the paper's values as black ticks."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(METRIC_LABELS), figsize=(4 * len(METRIC_LABELS), 3.6))
    x = np.arange(len(tasks))
    for ax, (metric, label) in zip(axes, METRIC_LABELS.items(), strict=True):
        for k, (p, colour) in enumerate(zip(PLANNERS, ("tab:gray", "tab:blue"), strict=True)):
            stats = [_stats(records, t, p, metric) for t in tasks]
            means, stds = [s[0] for s in stats], [s[1] for s in stats]
            ax.bar(x + (k - 0.5) * 0.38, means, 0.38, yerr=stds, capsize=3, color=colour, label=p)
            paper = [PAPER_TABLE1[metric][t][k] for t in tasks]
            ax.plot(
                x + (k - 0.5) * 0.38, paper, "k_", ms=14, mew=2, label="paper" if k == 0 else None
            )
        ax.set_xticks(x, tasks)
        ax.set_title(label, fontsize=9)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def render_paths(records: list[dict], tasks: tuple[str, ...], out: Path) -> dict[str, str]:
    """A filmstrip PNG and a GIF of the first successful mRRT path of each task."""
    from ..khr2hv import load
    from ..render import Renderer, render_path

    robot = load()
    renderer = Renderer(robot, width=240, height=240)
    made = {}
    try:
        for t in tasks:
            rec = next(
                (r for r in records if r["task"] == t and r["planner"] == "mRRT" and r["success"]),
                None,
            )
            if rec is None:
                continue
            png, gif = out / f"filmstrip_{t}.png", out / f"mrrt_{t}.gif"
            render_path(
                robot, np.array(rec["path"]), png, gif, n_frames=6, stance="r", renderer=renderer
            )
            made[t] = png.name
    finally:
        renderer.close()
    return made


def write(results: dict, cfg: ExperimentConfig) -> Path:
    """Write the results folder and return the report's path."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    records, tasks = results["records"], cfg.tasks
    fields = [k for k in records[0] if k not in ("path", "invalid_reasons")]
    with open(out / "trials.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields + ["invalid_reasons"])
        w.writeheader()
        for r in records:
            w.writerow(
                {**{k: r[k] for k in fields}, "invalid_reasons": json.dumps(r["invalid_reasons"])}
            )
    cfg_json = {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(cfg).items()}
    (out / "trials.json").write_text(json.dumps({"config": cfg_json, **results}, indent=1))
    table = table_markdown(records, tasks)
    (out / "table1.md").write_text(table + "\n")
    rel = relative_changes(records, tasks)
    bar_chart(records, tasks, out / "bars.png")
    strips = render_paths(records, tasks, out) if cfg.render else {}
    report = _report_text(results, cfg, table, rel, strips)
    (out / "report.md").write_text(report)
    return out / "report.md"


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
    t_c = np.mean([r["wall_time_s"] for r in records if r["planner"] == "cRRT"])
    t_m = np.mean([r["wall_time_s"] for r in records if r["planner"] == "mRRT"])
    e_m = np.mean(
        [r["evaluator_time_s"] / max(r["n_samples"], 1) for r in records if r["planner"] == "mRRT"]
    )
    it_m = np.mean(
        [
            (r["wall_time_s"] - r["evaluator_time_s"]) / max(r["iterations"], 1)
            for r in records
            if r["planner"] == "mRRT"
        ]
    )
    out += [
        "",
        f"- Wall time: mRRT takes {t_m / t_c:.1f}x cRRT's per run. Its planner overhead is "
        f"{it_m * 1e3:.1f} ms per iteration (snakes for GEODESIC_D, STEP and the goal test, relaxed in torch), "
        f"against {e_m * 1e3:.1f} ms per MuJoCo expansion: here the manifold operations, not the physics, "
        "dominate (see benchmarks/bench_planners.py).",
    ]
    return out


def _report_text(results, cfg, table, rel, strips) -> str:
    records = results["records"]
    inv, smp = rel["pooled"]["n_invalid"], rel["pooled"]["n_samples"]
    p_inv, p_smp = rel["paper_pooled"]["n_invalid"], rel["paper_pooled"]["n_samples"]
    lines = [
        "# Table 1 reproduction: cRRT versus mRRT on the KHR-2HV",
        "",
        f"{cfg.trials} seeded trials per task and planner; machine: {platform.processor() or platform.machine()}, "
        f"{cfg.workers} worker processes; total time {results['total_time_s'] / 60:.1f} min "
        f"(training and setup {results['prepare_time_s']:.1f} s).",
        "",
        "Cells: our mean ± standard deviation over successful trials (the paper's value in brackets).",
        "",
        table,
        "",
        "## mRRT versus cRRT",
        "",
        f"- Invalid samples, pooled over tasks as in the paper: mRRT needs {inv:.1%} of cRRT's "
        f"(paper: {p_inv:.1%}), {_direction(inv, p_inv)}.",
        f"- Planning steps (samples), pooled: mRRT needs {smp:.1%} of cRRT's, a change of {smp - 1:+.1%} "
        f"(paper: {p_smp - 1:+.1%}), {_direction(smp, p_smp)}.",
        "",
    ]
    lines += _findings(records, cfg)
    lines += [
        "",
        "| task | invalid samples | samples | path length | tree size |",
        "|---|---|---|---|---|",
    ]
    for t, d in rel["per_task"].items():
        lines.append(
            f"| {t} | {d['n_invalid']:+.1%} | {d['n_samples']:+.1%} | {d['path_length']:+.1%} | {d['tree_size']:+.1%} |"
        )
    lines += ["", "## Setup per task", "", "| task | step dx [rad] | tolerance | LSML held-out error | cached model |",
              "|---|---|---|---|---|"]  # fmt: skip
    for t, s in results["setups"].items():
        tr = s["training"]
        lines.append(
            f"| {t} | {s['step_size']:.4f} | {s['tolerance']:.4f} | {tr['heldout_error']:.2e} | {tr['cached']} |"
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
    lines += [
        "",
        "## How this run differs from the paper",
        "",
        "- Simulator: MuJoCo with our own KHR-2HV model (primitive boxes, published masses), not Webots.",
        "- Each expansion places the robot statically at q_near, commands q_new through the P servos "
        f"for {cfg.rollout.motion_time} s and holds {cfg.rollout.settle_time} s; the thresholds are in "
        "`RolloutConfig`.",
        "- The demonstrations are our own keyframed motions (robots/demonstrations), not the paper's.",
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
            f"mRRT path, {t} (trial {next(r['trial'] for r in records if r['task'] == t and r['planner'] == 'mRRT' and r['success'])}):",
            "",
            f"![{t}]({png})",
            "",
        ]
    return "\n".join(lines)
