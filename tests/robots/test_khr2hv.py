"""Robot facts, placement on a stance foot, and validation of configurations."""

import numpy as np
import pytest

from robots import InvalidConfigurationError, Support, leg_pose


def test_joints_and_planning_order(robot):
    assert len(robot.joint_names) == 17
    assert robot.planning_joints[:5] == (
        "l_hip_roll",
        "l_hip_pitch",
        "l_knee",
        "l_ankle_pitch",
        "l_ankle_roll",
    )
    assert [robot.joint_names[i] for i in robot.planning_index] == list(robot.planning_joints)
    assert (robot.planning_lower < robot.planning_upper).all()


def test_stand_is_within_limits(robot):
    robot.check(robot.stand)


@pytest.mark.parametrize("stance", ["l", "r"])
def test_place_on_foot_puts_sole_flat(robot, stance):
    import mujoco

    q = robot.stand + np.random.default_rng(0).uniform(-0.1, 0.1, 10)
    placed = robot.place_on_foot(q, stance)
    d = mujoco.MjData(robot.model)
    d.qpos[:] = placed.qpos
    mujoco.mj_kinematics(robot.model, d)
    sole = d.site(f"{stance}_sole")
    assert abs(sole.xpos[2]) < 1e-12 and np.allclose(sole.xpos[:2], 0, atol=1e-12)
    assert sole.xmat.reshape(3, 3)[2, 2] == pytest.approx(1.0, abs=1e-12)  # sole z-axis up


def test_stand_is_double_support(robot):
    placed = robot.place_on_foot(robot.stand)
    assert placed.support == "double" and abs(placed.other_sole_z) < 1e-9


def test_auto_stance_picks_the_lower_foot(robot):
    lift_left = np.array(leg_pose(0.6, 1.2, -0.06, "l") + leg_pose(0.35, 0.7, 0.06, "r"))
    placed = robot.place_on_foot(lift_left)
    assert placed.stance == Support.RIGHT and placed.other_sole_z > 0.005


def test_leg_pose_keeps_feet_flat(robot):
    k = robot.place_on_foot(
        np.array(leg_pose(0.5, 0.9, 0.1, "l") + leg_pose(0.2, 0.4, 0.1, "r")), "l"
    )
    assert k.stance == Support.LEFT


@pytest.mark.parametrize(
    "q, pattern",
    [
        (np.zeros(9), r"q must have shape \(10,\) or \(B, 10\); got \(9,\)"),
        (np.full(10, np.nan), r"l_hip_roll is not finite"),
        (
            np.r_[0, 0, 0.5, np.zeros(7)],
            r"joint l_knee=0.5000 rad is outside its limits \[-2.0944, 0.0873\]",
        ),
    ],
)
def test_check_rejects_bad_configurations(robot, q, pattern):
    with pytest.raises(InvalidConfigurationError, match=pattern):
        robot.check(q)


def test_bad_stance(robot):
    with pytest.raises(
        InvalidConfigurationError, match="stance must be 'left'/'l', 'right'/'r' or 'auto'; got 'x'"
    ):
        robot.place_on_foot(robot.stand, "x")
