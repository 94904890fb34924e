"""The Table 1 experiment: a reduced run end to end, the model cache, and the table layout."""

import csv
import json

import pytest

from robots import RobotError
from robots.experiments import ExperimentConfig, prepare_task, table_markdown
from robots.experiments.cli import main, parse


def test_reduced_run_end_to_end(tmp_path, capsys):
    out = tmp_path / "table1"
    main(["--trials", "1", "--seed", "1", "--max-iterations", "1000", "--out", str(out)])
    for name in ("trials.csv", "trials.json", "table1.md", "report.md", "bars.png"):
        assert (out / name).stat().st_size > 0, name
    for task in ("step", "kick", "backstep"):
        assert (out / f"filmstrip_{task}.png").stat().st_size > 10_000
        assert (out / f"mrrt_{task}.gif").stat().st_size > 10_000
    assert len(list((out / "models").glob("*.safetensors"))) == 3
    with open(out / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and {r["planner"] for r in rows} == {"cRRT", "mRRT"}
    assert all(r["success"] == "True" for r in rows), [
        (r["task"], r["planner"], r["status"]) for r in rows
    ]
    table = (out / "table1.md").read_text()
    assert "n/a" not in table and "nan" not in table  # every cell filled
    assert table.count("\n") == 2 + 5 + 2  # header, rule, 5 metrics, successes, time
    report = (out / "report.md").read_text()
    assert "the paper" in report and "## mRRT versus cRRT" in report
    data = json.loads((out / "trials.json").read_text())
    assert (
        data["config"]["trials"] == 1
        and len(data["records"][0]["path"]) == data["records"][0]["path_length"]
    )
    assert "done in" in capsys.readouterr().out


def test_model_cache_is_keyed_by_data_and_config(tmp_path, robot):
    cfg = ExperimentConfig(out=tmp_path)
    first = prepare_task("kick", cfg, robot)
    again = prepare_task("kick", cfg, robot)
    assert first.training["cached"] is False and again.training["cached"] is True
    assert again.checkpoint == first.checkpoint and again.step_size == first.step_size
    other = prepare_task(
        "kick", ExperimentConfig(out=tmp_path, lsml=cfg.lsml.__class__(n_centres=30)), robot
    )
    assert other.checkpoint != first.checkpoint


def test_same_settings_for_every_task():
    cfg = parse([])
    assert cfg.tasks == ("step", "kick", "backstep") and cfg.trials == 10
    assert cfg.goal_bias == 0.1


def test_quick_flag_sizes_down():
    cfg = parse(["--quick"])
    assert cfg.trials == 2 and cfg.max_iterations == 800


def test_bad_settings():
    with pytest.raises(RobotError, match="unknown task 'walk'"):
        ExperimentConfig(tasks=("walk",))
    with pytest.raises(RobotError, match="trials must be an integer >= 1; got 0"):
        ExperimentConfig(trials=0)


def test_table_shows_paper_values_beside_ours():
    rec = dict(
        task="step",
        success=True,
        path_length=10,
        n_samples=20,
        tree_size=15,
        n_invalid=5,
        smoothness=0.01,
        wall_time_s=1.0,
    )
    records = [dict(rec, planner="cRRT"), dict(rec, planner="mRRT", n_invalid=1)]
    table = table_markdown(records, ("step",))
    assert "| Average number of invalid samples | 5.0 ± 0.0 (140.6) | 1.0 ± 0.0 (74.4) |" in table
