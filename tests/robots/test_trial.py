"""The trial core: settings and setups as JSON values, one trial in process without globals, the
continuous execution fields, the runner worker, and the reproducible smoothness."""

import json
import math

import numpy as np
import pytest
import torch

from planners.metrics import smoothness_nrmse
from robots import RobotError
from robots.experiments import PlannerSettings, TaskSetup, TrialWorker, prepare_task, run_trial
from robots.experiments.trial import smoothness, swing_position
from robots.runner import Job, RunnerConfig, run_jobs
from robots.sim import ExecutionConfig

EXEC_KEYS = {"executable", "exec_reason", "exec_failed_segment", "task_error_mm", "end_support"}


@pytest.fixture(scope="module")
def step_setup(tmp_path_factory, robot):
    return prepare_task("step", tmp_path_factory.mktemp("models"), robot=robot)


def test_settings_defaults_are_table1s_and_round_trip():
    s = PlannerSettings()
    assert (s.goal_bias, s.max_iterations, s.tolerance_steps, s.crrt_norm) == (0.1, 3000, 1.0, 2)
    assert s.backend == "auto" and s.sampling == "box" and s.max_time_s is None
    t = PlannerSettings(step_scale=0.5, sampling="manifold", max_time_s=3.0)
    assert PlannerSettings.from_json(json.loads(json.dumps(t.to_json()))) == t
    assert PlannerSettings.from_json({}) == s


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"goal_bias": 1.5}, "goal_bias"),
        ({"step_scale": math.inf}, "step_scale"),
        ({"tolerance_steps": math.inf}, "tolerance_steps"),
        ({"tolerance_steps": 0}, "tolerance_steps"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"crrt_norm": 3}, "crrt_norm"),
        ({"backend": "gpu"}, "backend"),
        ({"sampling": "grid"}, "sampling"),
        ({"max_time_s": -1.0}, "max_time_s"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(kw, match):
    with pytest.raises(RobotError, match=match):
        PlannerSettings(**kw)


def test_unknown_setting_key_is_refused():
    with pytest.raises(RobotError, match="unknown planner settings"):
        PlannerSettings.from_json({"goalbias": 0.2})


def test_setup_is_json_and_round_trips(step_setup):
    s = step_setup
    assert s.task == "step" and s.source.endswith("step.json") and s.end_support == "double"
    assert s.stance == "r" and s.trajectories is None and s.training["cached"] is False
    assert TaskSetup.from_json(json.loads(json.dumps(s.to_json()))) == s
    assert all(lo <= hi for lo, hi in zip(s.lower, s.upper, strict=True))


def test_prepare_task_takes_a_file_path_and_a_subset(tmp_path, robot, step_setup):
    from robots.demonstrations.data import DATA_DIR

    sub = prepare_task(DATA_DIR / "step.json", tmp_path, robot=robot, trajectories=[0, 2])
    assert sub.trajectories == (0, 2) and sub.checkpoint != step_setup.checkpoint
    with pytest.raises(RobotError, match="trajectories"):
        prepare_task("step", tmp_path, robot=robot, trajectories=[0, 0])
    with pytest.raises(RobotError, match="bound_margin"):
        prepare_task("step", tmp_path, robot=robot, bound_margin=math.inf)
    with pytest.raises(RobotError, match="nope"):
        prepare_task(tmp_path / "nope.json", tmp_path, robot=robot)


def test_one_trial_in_process_with_execution(step_setup, robot, evaluator):
    threads = torch.get_num_threads()
    kw = dict(robot=robot, evaluator=evaluator, execution=ExecutionConfig())
    settings = PlannerSettings(max_iterations=600)
    rec = run_trial(step_setup, "cRRT", 3, settings, **kw)
    assert torch.get_num_threads() == threads  # no process-wide change
    assert json.loads(json.dumps(rec)) == rec  # plain JSON
    assert rec["success"] and EXEC_KEYS <= set(rec) and rec["seed"] == 3
    assert isinstance(rec["executable"], bool) and rec["task_error_mm"] >= 0
    assert rec["settings"] == settings.to_json() and "planning_time_s" in rec
    assert len(rec["path"]) == rec["path_length"]
    assert rec["end"] == "connected" and rec["goal_distance"] == 0.0
    assert np.abs(np.array(rec["path"][-1]) - step_setup.goal).max() <= 1e-9
    assert rec["end_support"] == step_setup.end_support == "double"
    again = run_trial(step_setup, "cRRT", 3, settings, **kw)
    strip = lambda r: {k: v for k, v in r.items() if not k.endswith("_time_s")}  # noqa: E731
    assert strip(again) == strip(rec)  # same seed, same record
    # a far target makes the same motion's error larger: the error is measured, not assumed
    far = run_trial(step_setup, "cRRT", 3, settings, target=[1.0, 1.0, 1.0], **kw)
    assert far["task_error_mm"] > rec["task_error_mm"] + 500


def test_no_path_is_not_executed(step_setup, robot, evaluator):
    rec = run_trial(step_setup, "cRRT", 0, PlannerSettings(max_iterations=1), robot=robot,
                    evaluator=evaluator, execution=ExecutionConfig())  # fmt: skip
    assert not rec["success"] and rec["executable"] is False and rec["exec_reason"] == "no path"
    assert rec["task_error_mm"] is None


def test_goal_override_and_bad_goal(step_setup, robot, evaluator):
    goal = np.array(step_setup.start) + 0.5 * (np.array(step_setup.goal) - step_setup.start)
    rec = run_trial(step_setup, "cRRT", 0, PlannerSettings(max_iterations=400), robot=robot,
                    evaluator=evaluator, goal=goal)  # fmt: skip
    assert rec["goal"] == goal.tolist() and "executable" not in rec
    if rec["success"]:  # the path ends on the goal itself
        assert np.abs(np.array(rec["path"][-1]) - goal).max() <= 1e-9
    with pytest.raises(RobotError, match="goal"):
        run_trial(step_setup, "cRRT", 0, robot=robot, evaluator=evaluator, goal=[0.0, 1.0])
    with pytest.raises(RobotError, match="seed"):
        run_trial(step_setup, "cRRT", -1, robot=robot, evaluator=evaluator)
    with pytest.raises(RobotError, match="unknown planner"):
        run_trial(step_setup, "MRRT", 0, robot=robot, evaluator=evaluator)


def test_swing_position_of_the_goal_is_a_step_forward(step_setup, robot):
    p = swing_position(robot, step_setup.goal, "r")
    assert 0.01 < p[0] < 0.1 and abs(p[2]) < 0.01  # the left foot ahead, on the floor


def test_worker_runs_jobs_in_process_and_restores_threads(step_setup):
    params = {"setup": step_setup.to_json(), "planner": "cRRT", "seed": 1,
              "settings": {"max_iterations": 300}, "labels": {"trial": 7},
              "execution": {}, "rollout": {"motion_time": 0.25}}  # fmt: skip
    threads = torch.get_num_threads()
    summary = run_jobs([Job("a", params)], TrialWorker, RunnerConfig(progress=False))
    assert torch.get_num_threads() == threads
    rec = summary.records[0]
    assert rec.ok, rec.error
    assert rec.record["trial"] == 7 and rec.record["seed"] == 1 and EXEC_KEYS <= set(rec.record)


def test_smoothness_equals_the_planners():
    rng = np.random.default_rng(0)
    for t in (3, 5, 14, 60):
        p = np.cumsum(rng.normal(size=(t, 10)), 0)
        p[:, 3] = 0.0  # a joint that does not move
        ref = smoothness_nrmse(torch.tensor(p))
        assert abs(smoothness(p) - ref) < 1e-12, (t, smoothness(p), ref)
    line = np.linspace(0, 1, 20)[:, None] * np.ones((1, 4))
    assert smoothness(line) < 1e-12


@pytest.mark.parametrize("planner", ["cRRT-Connect", "mRRT-Connect"])
def test_a_bidirectional_trial_ends_on_the_goal_with_edges_valid_forward(
    planner, step_setup, robot, evaluator
):
    """RRT-Connect on the humanoid: the path ends on the goal configuration, every edge
    re-judged by the rollout evaluator in the direction of motion passes, and the same seed
    gives the same record."""
    settings = PlannerSettings(max_iterations=600)
    rec = run_trial(step_setup, planner, 1, settings, robot=robot, evaluator=evaluator)
    assert rec["success"] and rec["end"] == "connected", rec["stop_reason"]
    assert rec["planner"] == planner
    path = torch.tensor(rec["path"], dtype=torch.float64)
    assert float((path[-1] - torch.tensor(step_setup.goal)).abs().max()) <= 1e-9
    assert float((path[0] - torch.tensor(step_setup.start)).abs().max()) == 0.0
    ev = evaluator.evaluate(path[:-1], path[1:])
    bad = [r for v, r in zip(ev.valid, ev.reasons, strict=True) if not bool(v)]
    assert not bad, bad
    again = run_trial(step_setup, planner, 1, settings, robot=robot, evaluator=evaluator)
    strip = lambda r: {k: v for k, v in r.items() if not k.endswith("_time_s")}  # noqa: E731
    assert strip(again) == strip(rec)
