"""The issue's "must hold" experiments, 10 trials each (slow; the cheap tests of the same
behaviours are in tests/robots/test_phase.py; benchmarks/bench_phase.py prints the tables)."""

from __future__ import annotations

import pytest

from robots.experiments import phase
from robots.khr2hv.stateful import stateful_evaluator

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def rollout(robot):
    return stateful_evaluator(robot)


def test_mrrt_state_kicks_at_the_demonstrations_speed(robot, rollout, tmp_path_factory):
    setup = phase.prepare_phase_task("kick", tmp_path_factory.mktemp("cache"), robot,
                                     rollout.segment_time)  # fmt: skip
    goal = phase.configuration_goal(setup, rollout)
    recs, models = [], {}
    for seed in range(10):
        p = phase.state_planner("mRRT-state", setup, rollout, goal, seed, max_iterations=3000,
                                models=models)  # fmt: skip
        rec = phase.run_state_trial(p, rollout)
        rec.pop("_result")
        recs.append(rec)
    ok = [r for r in recs if r["executes"]]
    assert len(ok) >= 9, [r["goal_reason"] for r in recs]
    assert all(r["replay_exact"] for r in recs if r["success"])
    assert max(r["motion_duration_s"] for r in ok) <= 1.5 * setup.duration


def test_mrrt_state_walks_to_a_world_placement(robot, rollout, tmp_path_factory):
    setup = phase.prepare_phase_task("walk", tmp_path_factory.mktemp("cache"), robot,
                                     rollout.segment_time)  # fmt: skip
    goal = phase.world_goal(setup, rollout, robot)
    reached, models = 0, {}
    for seed in range(10):
        p = phase.state_planner("mRRT-state", setup, rollout, goal, seed, max_iterations=5000,
                                models=models, world=True)  # fmt: skip
        rec = phase.run_state_trial(p, rollout)
        res = rec.pop("_result")
        if rec["executes"]:
            assert max(goal.errors(res.states[-1]).values()) <= 0.01
            reached += 1
    assert reached >= 8
