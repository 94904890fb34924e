"""Stateful MuJoCo segments (robots.sim.state_rollout), their goals and the phase-space
helpers: exact replay, what a segment judges, bad input. Cheap; the 10-trial experiments are
in tests/robots/test_phase_slow.py (marked slow) and benchmarks/bench_phase.py."""

from __future__ import annotations

import numpy as np
import pytest

from planners.state_tree import StateTreeConfig, StateTreePlanner
from robots.demonstrations import as_task
from robots.exceptions import InvalidConfigurationError, RobotError
from robots.experiments.phase import finite_difference_velocity, phase_points, velocity_scale
from robots.khr2hv.stateful import stateful_evaluator
from robots.sim.state_goals import ConfigurationStateGoal, WorldPlacementGoal
from robots.sim.state_rollout import StatefulRollout, StateRolloutConfig
from robots.sim.support import Support


@pytest.fixture(scope="module")
def rollout(robot):
    return stateful_evaluator(robot)


@pytest.fixture(scope="module")
def kick():
    return np.asarray(as_task("kick").demonstrations.trajectories[0])


def test_the_root_is_the_demonstrations_start_at_rest(rollout, robot):
    root = rollout.root_state()
    assert np.array_equal(rollout.configuration(root), robot.stand)
    assert not rollout.velocity(root).any() and rollout.time(root) == 0.0


def test_segments_chained_from_stored_states_equal_one_continuous_simulation(rollout, kick):
    s, states, segs = rollout.root_state(), [], []
    for k in (8, 16, 24, 32):
        e = rollout.expand(s, kick[k])
        assert e.valid, e.reason
        states.append(e.state)
        segs.append(e.segment)
        s = e.state
    replayed = rollout.replay(rollout.root_state(), segs)
    assert all(np.array_equal(a, b) for a, b in zip(replayed, states, strict=True))
    assert rollout.time(states[-1]) == pytest.approx(4 * rollout.segment_time)
    assert rollout.velocity(states[-1]).any()  # the motion goes on: no settling in a segment


def test_a_found_state_path_replays_bit_identically(rollout, kick):
    goal = ConfigurationStateGoal(rollout, kick[16], 0.05)
    cfg = StateTreeConfig(step_size=0.2, goal_bias=0.5, max_iterations=60, seed=0)
    res = StateTreePlanner(rollout.root_state(), goal, kick.min(0) - 0.1, kick.max(0) + 0.1,
                           rollout, cfg).solve()  # fmt: skip
    assert res.success and res.goal_reason == "ok"
    replayed = rollout.replay(res.states[0], res.segments)
    assert all(np.array_equal(a, b) for a, b in zip(replayed, res.states[1:], strict=True))
    assert np.array_equal(res.path.numpy()[-1], rollout.configuration(res.states[-1]))


def test_a_violent_segment_is_invalid_with_its_reason(rollout, robot):
    q = robot.stand.copy()
    q[1] += 1.2  # left hip pitch forward at full speed from a double stance
    q[6] -= 1.2
    e = rollout.expand(rollout.root_state(), q)
    assert not e.valid and e.reason in ("fell", "tilt", "support lost", "gyro",
                                        "ground contact other than the feet")  # fmt: skip


def test_bad_states_and_targets_are_refused_naming_the_problem(rollout, robot):
    root = rollout.root_state()
    with pytest.raises(InvalidConfigurationError, match="state must be a finite"):
        rollout.expand(root[:-1], robot.stand)
    with pytest.raises(InvalidConfigurationError, match="q_target must have shape"):
        rollout.expand(root, robot.stand[:3])
    bad = robot.stand.copy()
    bad[0] = np.nan
    e = rollout.expand(root, bad)
    assert not e.valid and "q_target rejected" in e.reason and "not finite" in e.reason
    with pytest.raises(InvalidConfigurationError, match="segment_time"):
        StatefulRollout(robot, StateRolloutConfig(segment_time=0.001))
    with pytest.raises(InvalidConfigurationError, match="segment_time"):
        StateRolloutConfig(segment_time=float("nan"))


def test_a_world_placement_goal_measures_both_feet_in_the_world(rollout):
    root = rollout.root_state()
    sites = rollout.sites(root)
    left, right = sites[Support.LEFT], sites[Support.RIGHT]
    g = WorldPlacementGoal(rollout, left + [0.03, 0, 0], right + [0.04, 0, 0],
                           rollout.configuration(root))  # fmt: skip
    err = g.errors(root)
    assert err[Support.LEFT] == pytest.approx(0.03) and err[Support.RIGHT] == pytest.approx(0.04)
    a = g.assess(root)
    assert not a.reached and a.distance == pytest.approx(0.05)
    here = WorldPlacementGoal(rollout, left, right, rollout.configuration(root)).assess(root)
    assert here.reached and here.samples == 1  # at rest in double support after the hold


def test_finite_differences_are_exact_on_a_ramp_and_tau_balances_the_halves():
    t = np.arange(11)[:, None] * 0.005
    q = np.hstack([2.0 * t, -3.0 * t])
    assert np.allclose(finite_difference_velocity(q, 0.005), [2.0, -3.0], atol=1e-12)
    sine = np.sin(np.linspace(0, 2 * np.pi, 201))[:, None] * [1.0, 0.5]
    tau = velocity_scale([sine], 0.01)
    p = phase_points(sine, 0.01, tau)
    assert p[:, :2].var(0).sum() == pytest.approx(p[:, 2:].var(0).sum())
    with pytest.raises(RobotError, match="dt"):
        finite_difference_velocity(q, 0.0)


def test_the_capture_point_test_of_a_vertex_uses_the_hull_of_the_soles_in_contact():
    from robots.sim.state_rollout import _inside_convex_hull

    square = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1], [0.05, 0.05]])
    assert _inside_convex_hull(np.array([0.05, 0.05]), square, 0.0)
    assert _inside_convex_hull(np.array([0.05, 0.05]), square, 0.04)
    assert not _inside_convex_hull(np.array([0.05, 0.05]), square, 0.06)  # margin too wide
    assert not _inside_convex_hull(np.array([0.11, 0.05]), square, 0.0)
    assert not _inside_convex_hull(np.array([0.0, 0.0]), square[:2], 0.0)  # no area


def test_a_standing_root_is_capturable_and_a_pushed_one_is_not(rollout, robot):
    import mujoco

    d = mujoco.MjData(robot.model)
    mujoco.mj_setState(robot.model, d, rollout.root_state(), mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(robot.model, d)
    assert rollout._capturable(d, True, True, 0.0)
    d.qvel[robot.root_dof + 1] = 1.0  # the whole robot sliding sideways at 1 m/s
    mujoco.mj_forward(robot.model, d)
    assert not rollout._capturable(d, True, True, 0.0)


def test_motion_duration_of_a_state_record_is_its_own_and_a_failed_plan_has_none(robot):
    from robots.experiments.phase import motion_duration, motion_duration_row

    recs = [
        {"planner": "mRRT-state", "success": True, "motion_duration_s": 0.48},
        {"planner": "mRRT-state", "success": True, "motion_duration_s": 0.52},
        {"planner": "mRRT-state", "success": False, "motion_duration_s": None},
    ]
    assert motion_duration(recs[2]) is None
    assert motion_duration_row(recs, ["mRRT-state", "cRRT-state"]) == {
        "mRRT-state": pytest.approx(0.5),
        "cRRT-state": None,
    }
    quasi = {"planner": "mRRT", "success": True, "path": [robot.stand.tolist()] * 2}
    with pytest.raises(RobotError, match="needs the robot"):
        motion_duration(quasi)
    assert motion_duration(quasi, robot) == pytest.approx(0.05)  # one minimum-length segment


def test_an_unknown_state_planner_is_refused_before_any_work(rollout):
    from robots.experiments.phase import state_planner

    with pytest.raises(RobotError, match="unknown stateful planner 'mRRT-states'"):
        state_planner("mRRT-states", None, rollout, None, 0)


def test_a_sole_planted_off_its_mark_costs_its_step_again(rollout):
    root = rollout.root_state()
    sites = rollout.sites(root)
    left, right = sites[Support.LEFT], sites[Support.RIGHT]
    start = {Support.LEFT: left - [0.02, 0, 0], Support.RIGHT: right}  # the left has stepped
    g = WorldPlacementGoal(rollout, left + [0.03, 0, 0], right + [0.04, 0, 0],
                           rollout.configuration(root), start=start)  # fmt: skip
    # left: planted 30 mm off after a 20 mm step, charged its whole 50 mm step again; the
    # right has not stepped yet: its 40 mm as they are
    assert g.assess(root).distance == pytest.approx(np.hypot(0.03 + 0.05, 0.04))
    assert g.errors(root)[Support.LEFT] == pytest.approx(0.03)  # the verdict's measure


def test_the_goal_bias_lands_a_swing_sole_on_its_placement(rollout, robot, kick):
    from robots.sim import LegIK

    s = rollout.root_state()
    for k in range(8, 64, 8):  # the kick lifts the left sole off the ground
        s = rollout.expand(s, kick[k]).state
        if rollout.contacts(s) == {Support.LEFT: False, Support.RIGHT: True}:
            break
    else:
        pytest.fail("the kick never stood on the right sole alone")
    sites = rollout.sites(s)
    want = sites[Support.LEFT][:2] + [0.01, 0.005]
    g = WorldPlacementGoal(rollout, want, sites[Support.RIGHT], kick[-1])
    q = g.target_for(s)
    pos, rot = rollout.root_frame(s)
    soles = pos + LegIK(robot).sole_positions(q) @ rot.T  # (2, 3) in the world
    assert soles[0][:2] == pytest.approx(want, abs=1e-6)  # the swing sole over its mark
    assert soles[1] == pytest.approx(sites[Support.RIGHT], abs=1e-6)  # the stance one stays


def test_after_a_landing_the_goal_bias_shifts_the_pelvis_over_the_landed_sole(rollout, robot):
    from robots.sim import LegIK

    root = rollout.root_state()  # both soles down; the left one is on its mark already
    sites = rollout.sites(root)
    g = WorldPlacementGoal(rollout, sites[Support.LEFT], sites[Support.RIGHT] + [0.05, 0, 0],
                           rollout.configuration(root))  # fmt: skip
    assert not rollout.capturable_on(root, Support.LEFT)  # standing on both: no lift yet
    q = g.target_for(root)
    pos, rot = rollout.root_frame(root)
    com, _ = rollout.balance(root)
    offset = np.array([*(sites[Support.LEFT][:2] - com), 0.0])
    assert np.linalg.norm(offset) > 0.03  # the CoM stands between the soles
    shift = offset * (g.SHIFT / np.linalg.norm(offset))  # the most one step moves the pelvis
    feet = LegIK(robot).sole_positions(q)  # (2, 3) root frame
    # both soles stay where they stand, under a pelvis moved toward the left sole by (part of,
    # as far as the legs reach) SHIFT along the CoM's offset to it
    moved = [part for part in (1.0, 0.5, 0.25)
             if np.allclose(pos + part * shift + feet @ rot.T,
                            [sites[Support.LEFT], sites[Support.RIGHT]], atol=1e-6)]  # fmt: skip
    assert moved, "the soles moved, or the pelvis moved otherwise"
    both_off = WorldPlacementGoal(rollout, sites[Support.LEFT] + [0.05, 0, 0],
                                  sites[Support.RIGHT] + [0.05, 0, 0],
                                  rollout.configuration(root))  # fmt: skip
    assert both_off.target_for(root) is None  # the first step: the fixed target
