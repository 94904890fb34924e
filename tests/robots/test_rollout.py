"""The rollout evaluator judges the motions the issue lists, batched like sequential."""

import numpy as np
import pytest

import robots
from robots import InvalidConfigurationError, RolloutConfig, RolloutEvaluator, leg_pose


def test_standing_holds_two_seconds(robot):
    ev = RolloutEvaluator(robot, RolloutConfig(motion_time=2.0, settle_time=0.005))
    q = robot.stand[None]
    res = ev.evaluate(q, q, record=True)
    assert res.reasons == ["ok"] and res.support == ["double"]
    assert res.max_tilt_deg[0] < 1.0, res.max_tilt_deg
    assert np.abs(res.trajectory[0] - robot.stand).max() < 0.02
    ev.close()


def test_commanded_fall_is_invalid(robot, evaluator):
    q = robot.stand.copy()
    q[1] += 1.2  # both hips flexed hard: the torso pitches forward
    q[6] -= 1.2
    res = evaluator.evaluate(robot.stand[None], q[None])
    assert res.reasons[0] in ("fell", "tilt"), res.reasons
    assert not bool(res.valid[0])


def test_arm_into_torso_is_self_collision(robot, evaluator):
    f0 = robot.full(robot.stand)[None]
    f1 = f0.copy()
    f1[0, robot.joint_names.index("r_shoulder_roll")] = 0.9  # right arm rolled inward
    res = evaluator.evaluate_full(f0, f1)
    assert res.reasons == ["self-collision"]


def test_arm_outward_is_fine(robot, evaluator):
    f0 = robot.full(robot.stand)[None]
    f1 = f0.copy()
    f1[0, robot.joint_names.index("r_shoulder_roll")] = -0.9
    assert evaluator.evaluate_full(f0, f1).reasons == ["ok"]


def test_slow_weight_shift_ends_in_single_support(robot):
    ev = RolloutEvaluator(robot, RolloutConfig(motion_time=1.0, settle_time=0.5, ramp=True))
    lean = np.array(leg_pose(0.35, 0.7, 0.21 - 0.06, "l") + leg_pose(0.45, 0.9, 0.21 + 0.06, "r"))
    res = ev.evaluate(robot.stand[None], lean[None])
    assert res.reasons == ["ok"] and res.support == ["left"], (res.reasons, res.support)
    ev.close()


def test_batched_equals_sequential(robot, evaluator):
    rng = np.random.default_rng(3)
    qf = robot.stand + rng.uniform(-0.04, 0.04, (6, 10))
    qt = qf + rng.uniform(-0.1, 0.1, (6, 10))
    batch = evaluator.evaluate(qf, qt)
    for i in range(6):
        one = evaluator.evaluate(qf[i : i + 1], qt[i : i + 1])
        assert one.reasons[0] == batch.reasons[i] and one.support[0] == batch.support[i]
        np.testing.assert_array_equal(one.end_state[0], batch.end_state[i])


def test_same_input_same_result(robot, evaluator):
    rng = np.random.default_rng(4)
    qf = robot.stand + rng.uniform(-0.04, 0.04, (4, 10))
    qt = qf + rng.uniform(-0.1, 0.1, (4, 10))
    a, b = evaluator.evaluate(qf, qt), evaluator.evaluate(qf, qt)
    assert a.reasons == b.reasons
    np.testing.assert_array_equal(a.end_state, b.end_state)


def test_nan_and_out_of_limit_inputs_are_invalid_with_reason(robot, evaluator):
    qf = np.repeat(robot.stand[None], 3, 0)
    qt = qf.copy()
    qt[0, 3] = np.nan
    qt[1, 2] = 1.0  # left knee hyper-extended beyond +5 deg
    res = evaluator.evaluate(qf, qt)
    assert res.reasons[0] == "q_to rejected: l_ankle_pitch is not finite (nan)"
    assert res.reasons[1].startswith("q_to rejected: joint l_knee=1.0000 rad is outside its limits")
    assert res.reasons[2] == "ok"
    assert res.valid.tolist() == [False, False, True]


def test_wrong_shape_is_an_error(evaluator):
    with pytest.raises(InvalidConfigurationError, match=r"shape \(B, 10\); got \(2, 9\)"):
        evaluator.evaluate(np.zeros((2, 9)), np.zeros((2, 9)))


def test_bad_config_values():
    with pytest.raises(
        InvalidConfigurationError, match="max_tilt_deg must be a finite number > 0; got -1"
    ):
        RolloutConfig(max_tilt_deg=-1)


def test_servo_time_constant(robot):
    sr = robots.step_response(robot, "head_yaw", 0.5)
    assert sr.time_constant == pytest.approx(0.1, abs=0.01)
    assert sr.angle[-1] == pytest.approx(0.5, abs=1e-3)


def test_velocity_clamp_limits_large_steps(robot):
    sr = robots.step_response(robot, "l_shoulder_pitch", 1.2)
    assert sr.peak_speed < 1.1 * 7.48, sr.peak_speed
    assert sr.angle[-1] == pytest.approx(1.2, abs=0.01)


def test_servo_targets_reach():
    from robots.khr2hv import MAX_SPEED, P_GAIN
    from robots.sim import servo_targets

    t = servo_targets(np.zeros((1, 1)), np.full((1, 1), 2.0), 40, 0.005, 0, MAX_SPEED, P_GAIN)[
        0, :, 0
    ]
    assert t[0] == pytest.approx(7.48 * (0.005 + 0.1))
    assert t[-1] == 2.0 and (np.diff(t) >= 0).all()


def test_non_foot_ground_contact_is_detected(robot):
    """With the fall thresholds relaxed, a fall is caught by the robot-floor contact counter."""
    cfg = RolloutConfig(
        motion_time=1.5, settle_time=0.1, fall_height=0.001, fall_tilt_deg=179, max_tilt_deg=179
    )
    ev = RolloutEvaluator(robot, cfg)
    q = robot.stand.copy()
    q[1] += 1.2
    q[6] -= 1.2
    assert ev.evaluate(robot.stand[None], q[None]).reasons == ["ground contact other than the feet"]
    ev.close()
