"""The Table 1 experiment: a reduced run end to end, the model cache, and the table layout."""

import csv
import dataclasses
import json
import math
import re

import pytest

from robots import RobotError
from robots.experiments import (
    ExperimentConfig,
    prepare_task,
    relative_changes,
    run,
    table_markdown,
)
from robots.experiments.cli import parse
from torchmanifold import LSMLConfig


@pytest.mark.slow  # 38 s; test_table1's 1-trial run is the default end-to-end check
def test_reduced_run_end_to_end(tmp_path):
    out = tmp_path / "table1"
    cfg = ExperimentConfig(trials=1, seed=1, max_iterations=1000, out=out)
    res = run(cfg, progress=False)
    for name in ("trials.csv", "trials.json", "table1.md", "report.md", "bars.png"):
        assert (out / name).stat().st_size > 0, name
    for task in ("step", "kick", "backstep"):
        assert (out / f"filmstrip_{task}.png").stat().st_size > 10_000
        assert (out / f"mrrt_{task}.gif").stat().st_size > 10_000
    assert len(list((tmp_path / "models").glob("*.safetensors"))) == 3  # beside, not inside
    with open(out / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and {r["planner"] for r in rows} == {"cRRT", "mRRT"}
    assert all(r["success"] == "True" for r in rows), [
        (r["task"], r["planner"], r["status"]) for r in rows
    ]
    assert {"executable", "task_error_mm", "exec_reason"} <= set(rows[0])
    table = (out / "table1.md").read_text()
    assert "n/a" not in table and "nan" not in table  # every cell filled
    assert table.count("\n") == 2 + 5 + 4  # header, rule, 5 metrics, successes, 2 exec, time
    assert "Executes start to goal as one motion" in table
    report = (out / "report.md").read_text()
    assert "the paper" in report and "## mRRT versus cRRT" in report
    assert "rows the paper does not have" in report
    data = json.loads((out / "trials.json").read_text())
    assert data["config"]["trials"] == 1 and data["records"] == res["records"]
    assert len(data["records"][0]["path"]) == data["records"][0]["path_length"]


def test_model_cache_is_keyed_by_data_and_config(tmp_path, robot):
    first = prepare_task("kick", tmp_path, robot=robot)
    again = prepare_task("kick", tmp_path, robot=robot)
    assert first.training["cached"] is False and again.training["cached"] is True
    assert again.checkpoint == first.checkpoint and again.step_size == first.step_size
    other = prepare_task("kick", tmp_path, lsml=LSMLConfig(n_centres=30), robot=robot)
    assert other.checkpoint != first.checkpoint


def test_same_settings_for_every_task():
    cfg = parse([])
    assert cfg.tasks == ("step", "kick", "backstep") and cfg.trials == 10
    assert cfg.goal_bias == 0.1


def test_quick_flag_sizes_down():
    cfg = parse(["--quick"])
    assert cfg.trials == 2 and cfg.max_iterations == 800


def test_bad_settings():
    with pytest.raises(RobotError, match="unknown task 'wlak'"):
        ExperimentConfig(tasks=("wlak",))
    with pytest.raises(RobotError, match="trials must be an integer >= 1; got 0"):
        ExperimentConfig(trials=0)


def _user_demos(tmp_path, name="mystep"):
    from robots.demonstrations import load_demonstrations, save

    demos = load_demonstrations("step")
    path = tmp_path / f"{name}.json"
    save(dataclasses.replace(demos, task=name), path)
    return path


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"tasks": ()}, "at least one task"),
        ({"tasks": ("step", "step")}, "'step' is given twice"),
        ({"tasks": "step"}, "sequence"),
        ({"tasks": ("/no/such/file.json",)}, "/no/such/file.json"),
        ({"tolerance_steps": math.inf}, "tolerance_steps"),
        ({"bound_margin": math.inf}, "bound_margin"),
        ({"bound_margin": math.nan}, "bound_margin"),
        ({"seed": -1}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"goal_bias": 2}, "goal_bias"),
        ({"planners": ("cRRT", "cRRT")}, "given twice"),
        ({"manifold_tolerance": 0}, "manifold_tolerance"),
    ],
)
def test_bad_config_values_are_caught_at_construction(kw, match):
    with pytest.raises(RobotError, match=re.escape(match)):
        ExperimentConfig(**kw)


def test_tasks_are_data_walk_and_files(tmp_path):
    cfg = ExperimentConfig(tasks=("walk", str(_user_demos(tmp_path))))
    assert cfg.tasks[0] == "walk" and cfg.tasks[1].endswith("mystep.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(RobotError, match="bad.json"):
        ExperimentConfig(tasks=(str(bad),))
    with pytest.raises(RobotError, match="both named 'step'"):
        from robots.demonstrations.data import DATA_DIR

        ExperimentConfig(tasks=("step", str(DATA_DIR / "step.json")))


def test_a_user_task_runs_one_trial_by_file_path(tmp_path):
    path = _user_demos(tmp_path)
    cfg = ExperimentConfig(tasks=(str(path),), trials=1, max_iterations=200, render=False,
                           out=tmp_path / "out", planners=("cRRT",))  # fmt: skip
    res = run(cfg, progress=False)
    assert [r["task"] for r in res["records"]] == ["mystep"]
    assert res["setups"]["mystep"]["source"] == str(path)
    assert "mystep cRRT" in (tmp_path / "out" / "table1.md").read_text()


def test_table_shows_paper_values_beside_ours():
    rec = dict(
        task="step",
        success=True,
        path_length=10,
        n_samples=20,
        tree_size=15,
        n_invalid=5,
        smoothness=0.01,
        planning_time_s=1.0,
        executable=True,
        task_error_mm=3.0,
    )
    records = [dict(rec, planner="cRRT"), dict(rec, planner="mRRT", n_invalid=1)]
    table = table_markdown(records, ("step",))
    assert "| Average number of invalid samples | 5.0 ± 0.0 (140.6) | 1.0 ± 0.0 (74.4) |" in table
    assert "| Executes start to goal as one motion | 1/1 | 1/1 |" in table
    assert "| Physical end error [mm] (median) | 3.0 | 3.0 |" in table


def test_table_for_a_task_the_paper_lacks():
    rec = dict(task="mine", success=True, path_length=10, n_samples=20, tree_size=15,
               n_invalid=5, smoothness=0.01, planning_time_s=1.0)  # fmt: skip
    records = [dict(rec, planner="cRRT"), dict(rec, planner="mRRT")]
    table = table_markdown(records, ("mine",))  # no KeyError
    assert "| Average number of invalid samples | 5.0 ± 0.0 | 5.0 ± 0.0 |" in table
    assert relative_changes(records, ("mine",))["paper_pooled"]["n_samples"] is None


def test_table_has_one_column_per_planner_and_paper_values_only_for_the_papers():
    rec = dict(task="step", success=True, path_length=10, n_samples=20, tree_size=15,
               n_invalid=5, smoothness=0.01, planning_time_s=1.0)  # fmt: skip
    names = ("cRRT", "mRRT", "cRRT-Connect", "mRRT-Connect")
    records = [dict(rec, planner=p, n_samples=20 + 10 * k) for k, p in enumerate(names)]
    table = table_markdown(records, ("step",), names)
    head = table.splitlines()[0]
    assert head == "| Task | step cRRT | step mRRT | step cRRT-Connect | step mRRT-Connect |"
    assert table.splitlines()[1] == "|---|---|---|---|---|"
    row = next(line for line in table.splitlines() if line.startswith("| Average number of inv"))
    assert row == (
        "| Average number of invalid samples | 5.0 ± 0.0 (140.6) | 5.0 ± 0.0 (74.4) | 5.0 ± 0.0 "
        "| 5.0 ± 0.0 |"
    )
    rel = relative_changes(records, ("step",), "mRRT", "mRRT-Connect")
    assert rel["per_task"]["step"]["n_samples"] == pytest.approx((50 - 30) / 30)
    assert rel["paper_pooled"]["n_samples"] is None  # the paper has no mRRT-Connect


def test_table1_cli_takes_planners_in_cli_spelling():
    from robots.experiments.cli import parse

    cfg = parse(["--planners", "crrt", "mrrt", "crrt-connect", "mrrt-connect", "--quick"])
    assert cfg.planners == ("cRRT", "mRRT", "cRRT-Connect", "mRRT-Connect")
    assert parse(["--quick"]).planners == ("cRRT", "mRRT")
    with pytest.raises(SystemExit):
        parse(["--planners", "rrt-connect"])
