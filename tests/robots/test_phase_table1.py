"""The stateful planners in Table 1 (robots.experiments.state_trial): a state planner's trial
record (motion duration, exact replay, its execution), the "motion duration [s]" row, and a
state planner refused for a robot without a stateful evaluator before any work. Cheap: a
small LSML fit and a few planner iterations; the CLI's bad-argument case is in
test_cli_bad_arguments.py."""

from __future__ import annotations

import pytest

from robots.exceptions import RobotError
from robots.experiments import ExperimentConfig
from robots.experiments import report as report_mod
from robots.experiments.planner_settings import PlannerSettings
from robots.experiments.trial import prepare_task, run_trial
from robots.sim import ExecutionConfig
from torchmanifold import LSMLConfig

SMALL_LSML = LSMLConfig(n_centres=8, n_iter=1, n_restarts=1, theta_solver="ridge")
"""A quick fit (both manifolds of a state trial are trained with the setup's settings)."""


@pytest.fixture(scope="module")
def kick_setup(robot, tmp_path_factory):
    return prepare_task("kick", tmp_path_factory.mktemp("models"), lsml=SMALL_LSML, robot=robot)


def test_a_state_planner_on_a_robot_without_a_stateful_evaluator_is_refused_at_once():
    with pytest.raises(RobotError, match="planner 'cRRT-state' .* task 'carry': robot 'arm'"):
        ExperimentConfig(tasks=("kick", "carry"), planners=("mRRT", "cRRT-state"))


def test_a_state_trial_record_is_its_replayed_motion(kick_setup, robot, evaluator):
    settings = PlannerSettings(max_iterations=60)
    models: dict = {}
    rec = run_trial(kick_setup, "cRRT-state", 0, settings, robot=robot, evaluator=evaluator,
                    models=models, execution=ExecutionConfig())  # fmt: skip
    assert rec["planner"] == "cRRT-state" and rec["segment_time_s"] == pytest.approx(0.04)
    assert rec["success"], rec.get("status")  # seed 0 finds the kick's goal within 60 iterations
    assert rec["replay_exact"] is True
    assert rec["motion_duration_s"] == pytest.approx(0.04 * (rec["path_length"] - 1))
    assert rec["executable"] == (rec["exec_reason"] == "ok")
    assert rec["task_error_mm"] is not None
    again = run_trial(kick_setup, "cRRT-state", 0, settings, robot=robot, evaluator=evaluator,
                      models=models, execution=ExecutionConfig())  # fmt: skip
    timings = ("planning_time_s", "evaluator_time_s", "execution_time_s")
    assert {k: v for k, v in again.items() if k not in timings} == {
        k: v for k, v in rec.items() if k not in timings
    }  # the same seed, the same record


def _rec(planner, success, duration=None):
    return {"task": "kick", "planner": planner, "success": success, "path_length": 3,
            "n_samples": 5, "tree_size": 4, "n_invalid": 1, "smoothness": 0.01,
            "planning_time_s": 0.1, "invalid_reasons": {}, "path": [],
            "motion_duration_s": duration}  # fmt: skip


def test_the_motion_duration_row_is_the_mean_over_found_paths():
    recs = [_rec("mRRT-state", True, 0.40), _rec("mRRT-state", True, 0.48),
            _rec("mRRT-state", False), _rec("cRRT-state", False)]  # fmt: skip
    setups = {"kick": {"robot": None, "source": "kick"}}
    planners = ("cRRT-state", "mRRT-state")
    durations = report_mod.motion_durations(recs, ("kick",), planners, setups)
    assert durations == {("kick", "cRRT-state"): None, ("kick", "mRRT-state"): pytest.approx(0.44)}
    table = report_mod.table_markdown(recs, ("kick",), planners, setups, durations=durations)
    row = next(line for line in table.splitlines() if line.startswith("| Motion duration"))
    assert row == "| Motion duration [s] (mean; demonstrations: kick 0.52) | n/a | 0.44 |"
    plain = report_mod.table_markdown(recs, ("kick",), planners, setups)
    assert "Motion duration" not in plain  # the paper's layout has no such row


def test_a_task_file_gone_since_the_run_started_costs_the_duration_label_only(tmp_path):
    assert report_mod.demonstration_duration({"source": str(tmp_path / "gone.json")}) is None
    (tmp_path / "bad.json").write_text("{")
    assert report_mod.demonstration_duration({"source": str(tmp_path / "bad.json")}) is None
