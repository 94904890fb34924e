"""Table 1, goals and sweep for any number of planners: `--planners` and `--baseline` in all
three, columns, ratios and plot lines from that list, and no planner's trials silently left out.
Cheap: tables and ratios of hand-made records, no planning."""

import argparse
import math
from types import SimpleNamespace

import pytest

from robots.exceptions import RobotError
from robots.experiments import ExperimentConfig, goals
from robots.experiments import sweep as sw
from robots.experiments.report import table_markdown

FOUR = ("cRRT", "mRRT", "cRRT-Connect", "mRRT-Connect")


def _record(planner, task="step", n_samples=20):
    return dict(task=task, planner=planner, success=True, path_length=10, n_samples=n_samples,
                tree_size=15, n_invalid=5, smoothness=0.01, planning_time_s=1.0)  # fmt: skip


def test_a_planner_missing_from_the_list_is_an_error_not_a_vanished_column():
    records = [_record(p) for p in ("cRRT", "mRRT", "cRRT-Connect")]
    with pytest.raises(RobotError, match=r"trials of \['cRRT-Connect'\]"):
        table_markdown(records, ("step",), ("cRRT", "mRRT"))


def test_the_baseline_defaults_to_the_first_planner_and_must_be_one_of_them():
    assert ExperimentConfig(planners=("mRRT", "cRRT"), render=False).baseline == "mRRT"
    cfg = ExperimentConfig(planners=FOUR, baseline="mRRT", render=False)
    assert cfg.baseline == "mRRT" and cfg.to_json()["baseline"] == "mRRT"
    with pytest.raises(RobotError, match="baseline 'mRRT-Connect' is not among"):
        ExperimentConfig(planners=("cRRT", "mRRT"), baseline="mRRT-Connect")
    with pytest.raises(RobotError, match="unknown planner 'RRT'"):
        ExperimentConfig(planners=("cRRT", "RRT"))


@pytest.mark.parametrize("command", ["table1", "goals", "sweep"])
def test_every_experiment_takes_planners_and_baseline_in_cli_spelling(command):
    from robots.experiments.cli.main import build_parser

    argv = [command, "--planners", "crrt", "MRRT", "mrrt-connect", "--baseline", "mrrt"]
    args = build_parser(command).parse_args(argv)
    assert args.planners == ["cRRT", "mRRT", "mRRT-Connect"] and args.baseline == "mRRT"


def _goals_args(**kw):
    base = dict(quick=False, no_lateral=False, max_iterations=None, trials=None, tasks=None,
                together=False, holdout=None, seed=0, planners=None, baseline=None)  # fmt: skip
    return argparse.Namespace(**{**base, **kw})


def test_goals_config_takes_planners_baseline_and_quick_iterations():
    cfg = goals.config_from_args(_goals_args(planners=list(FOUR), baseline="mRRT"))
    assert cfg.planners == FOUR and cfg.baseline == "mRRT"
    assert goals.config_from_args(_goals_args()).baseline == "cRRT"
    quick = goals.config_from_args(_goals_args(quick=True))
    assert quick.settings.max_iterations == 1000 and quick.trials == 2  # as --help says
    lone = goals.config_from_args(_goals_args(no_lateral=True))
    assert lone.settings.max_iterations == 3000 and lone.lateral == ()
    with pytest.raises(RobotError, match="baseline 'mRRT' is not among"):
        goals.GoalsConfig(planners=("cRRT",), baseline="mRRT")


def test_goals_report_has_a_row_per_planner_and_the_ratio_to_the_baseline():
    cfg = goals.GoalsConfig(tasks=("step",), planners=("cRRT", "mRRT", "mRRT-Connect"),
                            baseline="mRRT", trials=1, lateral=())  # fmt: skip
    row = dict(task="step", kind="interpolation", success=True, executable=True,
               task_error_mm=2.0, goal_status="ok", exec_reason=None)  # fmt: skip
    samples = zip(cfg.planners, (30, 20, 10), strict=True)
    rows = [dict(row, planner=p, n_samples=n) for p, n in samples]
    text = goals.report_markdown(cfg, [], [], rows, {"total": 1.0})
    assert "samples / mRRT's" in text
    lines = {ln.split(" | ")[2]: ln for ln in text.splitlines() if ln.startswith("| step | inter")}
    assert set(lines) == set(cfg.planners)
    assert lines["cRRT"].endswith("| 30.0 | 1.50 |")
    assert lines["mRRT-Connect"].endswith("| 10.0 | 0.50 |")
    with pytest.raises(RobotError, match="trials of"):
        goals.report_markdown(cfg, [], [], [*rows, dict(row, planner="cRRT-Connect",
                                                        n_samples=1)], {})  # fmt: skip


def _sweep_rows(spec):
    rows = []
    for k, p in enumerate(spec.planners):
        for s in (1.0, 2.0):
            rows.append({"task": "step", "point": f"step_scale={s:g}", "planner": p,
                         "step_scale": s, "success_rate": 1.0, "n_samples": 10.0 * (k + 1) * s,
                         "n_invalid": 2.0 * (k + 1), "wall_time_s": 1.0})  # fmt: skip
    return rows


def test_sweep_ratios_cover_every_planner_against_the_chosen_baseline():
    grid = sw.Grid((("step_scale", (1.0, 2.0)),))
    spec = sw.SweepSpec(tasks=("step",), planners=("cRRT", "mRRT", "mRRT-Connect"),
                        baseline="mRRT", grid=grid, trials=1)  # fmt: skip
    ratios = sw.ratio_rows(spec, _sweep_rows(spec))
    assert [(r["planner"], r["step_scale"]) for r in ratios] == [
        ("cRRT", 1.0), ("mRRT-Connect", 1.0), ("cRRT", 2.0), ("mRRT-Connect", 2.0)
    ]  # fmt: skip
    by = {(r["planner"], r["step_scale"]): r for r in ratios}
    assert by["cRRT", 2.0]["n_samples_ratio"] == pytest.approx(20 / 40)
    assert by["mRRT-Connect", 1.0]["n_samples_ratio"] == pytest.approx(30 / 20)
    assert all(r["baseline"] == "mRRT" for r in ratios)
    summary = SimpleNamespace(n_jobs=6, n_resumed=0, n_failed=0, backend="local", workers=1)
    text = sw.report_markdown(spec, ["step"], _sweep_rows(spec), ratios, summary, [], 1.0)
    assert "| step_scale | planner | success | success mRRT | samples | samples mRRT |" in text
    assert "| 2 | mRRT-Connect | 1.00 | 1.00 | 60.0 | 40.0 | 1.50 |" in text
    assert "| 1 | cRRT |" in text
    with pytest.raises(RobotError, match="trials of"):
        sw.report_markdown(sw.SweepSpec(tasks=("step",), grid=grid, trials=1), ["step"],
                           _sweep_rows(spec), [], summary, [], 1.0)  # fmt: skip


def test_one_planner_sweeps_have_no_ratio_and_a_bad_baseline_is_refused():
    spec = sw.SweepSpec(tasks=("step",), planners=("mRRT",), trials=1)
    assert spec.baseline == "mRRT" and sw.ratio_rows(spec, _sweep_rows(spec)) == []
    with pytest.raises(sw.SweepError, match="baseline 'cRRT' is not among"):
        sw.SweepSpec(tasks=("step",), planners=("mRRT",), baseline="cRRT")


def test_sweep_marginal_ratios_per_planner():
    grid = sw.Grid((("step_scale", (1.0, 2.0)),))
    spec = sw.SweepSpec(tasks=("step",), planners=FOUR, grid=grid, trials=1)
    records, info = [], {}
    for k, p in enumerate(FOUR):
        for pi, s in enumerate((1.0, 2.0)):
            jid = f"step/{s}/{p}"
            info[jid] = sw.JobInfo("step", pi, p, 0)
            rec = {"n_samples": (k + 1) * s, "n_invalid": 1, "planning_time_s": 1.0}
            records.append(SimpleNamespace(job_id=jid, ok=True, record=rec, wall_time_s=1.0))
    data = sw.marginal_ratios(spec, ["step"], records, info, "step_scale")
    assert list(data["step"]) == list(FOUR[1:])
    assert data["step"]["mRRT-Connect"]["n_samples"] == pytest.approx([4.0, 4.0])
    assert not any(math.isnan(v) for d in data["step"].values() for v in d["n_invalid"])


@pytest.mark.parametrize("command", ["table1", "goals", "sweep"])
def test_runner_flag_and_its_deprecated_old_name(command, capsys):
    from robots.experiments.cli.main import build_parser

    p = build_parser(command)
    assert p.parse_args([command]).runner == "local"
    assert p.parse_args([command, "--runner", "ray"]).runner == "ray"
    assert "deprecated" not in capsys.readouterr().err
    assert p.parse_args([command, "--backend", "ray"]).runner == "ray"
    assert "--backend is deprecated; use --runner" in capsys.readouterr().err


def test_a_grid_file_names_planners_and_baseline_in_either_spelling(tmp_path):
    f = tmp_path / "g.toml"
    f.write_text('tasks = ["step"]\nplanners = ["crrt", "mRRT", "mrrt-connect"]\n'
                 'baseline = "MRRT"\n[grid]\ngoal_bias = [0.1]\n')  # fmt: skip
    keys = sw.read_grid_file(f)
    spec = sw.SweepSpec(**keys)
    assert spec.planners == ("cRRT", "mRRT", "mRRT-Connect") and spec.baseline == "mRRT"


@pytest.mark.slow  # about 3.5 min: trains three manifolds and runs 48 trials
def test_table1_quick_with_four_planners_prints_four_columns_per_task(tmp_path, capsys):
    from robots.experiments.cli import main

    argv = ["table1", "--planners", "crrt", "mrrt", "crrt-connect", "mrrt-connect", "--quick",
            "--no-render", "--out", str(tmp_path / "t1")]  # fmt: skip
    assert main(argv) == 0
    head = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("| Task |"))
    cells = [c.strip() for c in head.strip("|").split("|")][1:]
    assert cells == [f"{t} {p}" for t in ("step", "kick", "backstep") for p in FOUR]
