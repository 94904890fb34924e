"""The one trial specification of Table 1, goals and sweep (strict JSON, errors naming the bad
key or value), task setups read as strictly, and the one failure policy: a trial that raises is
recorded, the others run, the results are written with it named, and the command exits 1."""

import csv
import json

import numpy as np
import pytest

from robots.demonstrations import as_task
from robots.exceptions import RobotError
from robots.experiments import planner_registry
from robots.experiments.trial import PlannerSettings, TaskSetup
from robots.experiments.trial_spec import TrialSpec
from robots.sim import ExecutionConfig


@pytest.fixture(scope="module")
def setup():
    """A step setup on the real robot (its first demonstrated ends), no trained model: the
    planners used here never load one."""
    q = np.asarray(as_task("step").demonstrations.trajectories[0])
    return TaskSetup("step", None, "no-model.pt", 0.05, q[0], q[-1], q.min(0) - 0.1,
                     q.max(0) + 0.1, training={"heldout_error": 0.0, "cached": False},
                     end_support=None)  # fmt: skip


def test_a_spec_round_trips_through_its_json(setup):
    spec = TrialSpec(setup, "mRRT", 3, PlannerSettings(goal_bias=0.2), goal=setup.goal,
                     target=(0.01, 0.02, 0.0), execution=ExecutionConfig(),
                     rollout={"motion_time": 0.25},
                     labels={"trial": 3, "point": "a=1"})  # fmt: skip
    data = json.loads(json.dumps(spec.to_json()))
    assert TrialSpec.from_json(data).to_json() == data
    assert TrialSpec.from_json({"setup": data["setup"], "planner": "cRRT", "seed": 0}).settings \
        == PlannerSettings()  # fmt: skip


@pytest.mark.parametrize(
    "change, message",
    [
        ({"seeds": 1}, r"unknown trial specification key\(s\) \['seeds'\]"),
        ({"seed": -1}, r"seed: expected an integer in \[0, 2\*\*63\); got -1"),
        ({"seed": True}, r"seed: expected an integer"),
        ({"planner": "xRRT"}, r"unknown planner 'xRRT'"),
        ({"goal": [0.0, 1.0]}, r"goal: expected 10 numbers; got 2"),
        ({"target": [0.0, float("nan"), 0.0]}, r"target: nan is not a finite number"),
        ({"settings": {"goalbias": 0.2}}, r"unknown planner settings \['goalbias'\]"),
        ({"settings": {"goal_bias": 2}}, r"goal_bias must be a number in \[0, 1\]; got 2"),
        ({"settings": "fast"}, r"planner settings are a table"),
        ({"execution": {"speed": 2}}, r"bad execution settings .*argument 'speed'"),
        ({"rollout": {"max_tilt": 20}}, r"bad rollout settings .*argument 'max_tilt'"),
        ({"labels": {"trial": [1]}}, r"labels: 'trial': \[1\] is not a name and a JSON scalar"),
        ({"setup": "step"}, r"setup: expected a table"),
    ],
)
def test_a_bad_key_or_value_is_named(setup, change, message):
    data = {**TrialSpec(setup, "cRRT", 0).to_json(), **change}
    with pytest.raises(RobotError, match=message):
        TrialSpec.from_json(data)


def test_a_missing_key_is_named(setup):
    with pytest.raises(RobotError, match=r"missing key\(s\) \['seed'\]"):
        TrialSpec.from_json({"setup": setup.to_json(), "planner": "cRRT"})


def test_task_setup_rejects_unknown_keys_and_reads_the_old_tolerance_key(setup):
    data = setup.to_json()
    with pytest.raises(RobotError, match=r"unknown task setup key\(s\) \['stanse'\]"):
        TaskSetup.from_json({**data, "stanse": "l"})
    with pytest.raises(RobotError, match=r"missing key\(s\) \['checkpoint'\]"):
        TaskSetup.from_json({k: v for k, v in data.items() if k != "checkpoint"})
    assert TaskSetup.from_json({**data, "tolerance": 0.05}) == setup  # written before 0.1


# ---- the failure policy: fault injection ---------------------------------------------------


@pytest.fixture
def faulty_crrt(monkeypatch):
    """cRRT whose trial with seed 1 raises; every other trial is the real cRRT."""
    real = planner_registry.PLANNERS["cRRT"]

    def crrt(problem, evaluator, setup, settings, seed, models):
        if seed == 1:
            raise RuntimeError("injected fault")
        return real(problem, evaluator, setup, settings, seed, models)

    monkeypatch.setattr(planner_registry, "PLANNERS", {"cRRT": crrt})


def test_table1_records_a_failed_trial_writes_the_set_and_exits_1(
    tmp_path, monkeypatch, setup, faulty_crrt, capsys
):
    from robots.experiments import table1
    from robots.experiments.cli import main

    monkeypatch.setattr(table1, "prepare", lambda cfg, progress=False: {"step": setup})
    monkeypatch.setattr(table1, "model_hashes", lambda setups: {})
    out = tmp_path / "t1"
    argv = ["table1", "--tasks", "step", "--planners", "crrt", "--trials", "2",
            "--max-iterations", "5", "--no-render", "--workers", "1",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 1
    assert "1 trials failed" in capsys.readouterr().err
    results = json.loads((out / "trials.json").read_text())
    assert [r["trial"] for r in results["records"]] == [0]
    assert [(f["planner"], f["trial"]) for f in results["failures"]] == [("cRRT", 1)]
    assert "injected fault" in results["failures"][0]["error"]
    table = (out / "table1.md").read_text()
    assert "| Successful trials | 0/2 (1 failed) |" in table
    report = (out / "report.md").read_text()
    assert "## Failed trials (1" in report and "step cRRT trial 1: RuntimeError: injected fault" \
        in report  # fmt: skip


def test_sweep_records_a_failed_trial_and_exits_1(tmp_path, monkeypatch, setup, faulty_crrt):
    from robots.experiments import sweep

    monkeypatch.setattr("robots.experiments.trial.prepare_task", lambda *a, **k: setup)
    p = __import__("argparse").ArgumentParser()
    sweep.add_arguments(p)
    out = tmp_path / "sw"
    args = p.parse_args(["--tasks", "step", "--planners", "crrt", "--trials", "2",
                         "--grid", "max_iterations=5", "--workers", "1",
                         "--out", str(out)])  # fmt: skip
    assert sweep.main(args) == 1
    (row,) = list(csv.DictReader((out / "points.csv").open()))
    assert (row["trials"], row["failed_jobs"]) == ("1", "1")


def test_goals_records_a_failed_trial_and_exits_1(tmp_path, monkeypatch, setup, faulty_crrt):
    from robots.experiments import goals

    target = goals.Target("step", "step_length=0.04", "interpolation", "step_length", 0.04, 3,
                          (0.04, 0.0, 0.0), (0.01, 0.05))  # fmt: skip
    goal = {"status": "ok", "message": "ok", "error_mm": 0.0, "off_manifold": 0.0,
            "support": None, "projection_start": None, "q": list(setup.goal),
            "swing_position": [0.04, 0.0, 0.0], "solve_time_s": 0.0}  # fmt: skip
    plan = [{"setup": setup, "train": [0, 1], "targets": [target], "goals": [goal],
             "references": {}}]  # fmt: skip
    monkeypatch.setattr(goals, "prepare", lambda *a, **k: plan)
    out = tmp_path / "goals"
    argv = ["--tasks", "step", "--planners", "crrt", "--trials", "2", "--max-iterations", "5",
            "--no-lateral", "--workers", "1", "--out", str(out)]  # fmt: skip
    assert goals.main(argv) == 1
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert [r["trial"] for r in rows] == ["0", "1"]
    assert rows[1]["exec_reason"] == "trial failed: RuntimeError: injected fault"
    assert rows[0]["exec_reason"] != rows[1]["exec_reason"]
