"""robots.sim is robot-agnostic: a second, modified MJCF (renamed joints, longer shanks) goes
through Robot, Kinematics, the rollout and IK; robot facts come from the model; support has one
type and one threshold family; bad inputs are refused with a clear error."""

import mujoco
import numpy as np
import pytest

from robots import InvalidConfigurationError, RolloutConfig, RolloutEvaluator
from robots.khr2hv import MAX_SPEED, P_GAIN, SCENE_XML, leg_pose, spec
from robots.sim import (
    FULL,
    FootSpec,
    Kinematics,
    LegIK,
    Robot,
    RobotSpec,
    Support,
    SupportThresholds,
    state_offset,
)

SHANK = 0.01  # the second model's shanks are 1 cm longer


@pytest.fixture(scope="module")
def other(tmp_path_factory):
    """A copy of the KHR-2HV scene with every joint, actuator and foot name prefixed "x_" and
    the ankles 1 cm lower: a second MJCF that shares no joint name with the shipped one."""
    s = mujoco.MjSpec.from_file(str(SCENE_XML))
    for j in s.joints:
        j.name = "x_" + j.name
    for a in s.actuators:
        a.name = "x_" + a.name
        a.target = "x_" + a.target
    for side in "lr":
        s.body(f"{side}_ankle").pos[2] -= SHANK
        s.site(f"{side}_sole").name = f"x_{side}_sole"
    path = tmp_path_factory.mktemp("other") / "other.xml"
    path.write_text(s.to_xml())
    base = spec(path)
    feet = {
        "left": FootSpec("x_l_sole", "l_sole_g", "l_touch", "l_foot_floor"),
        "right": FootSpec("x_r_sole", "r_sole_g", "r_touch", "r_foot_floor"),
    }
    names = tuple("x_" + j for j in base.planning_joints)
    robot = Robot(
        RobotSpec(
            scene=path,
            planning_joints=names,
            left=feet["left"],
            right=feet["right"],
            root_body=base.root_body,
            gyro=base.gyro,
            up_axis=base.up_axis,
            self_contact=base.self_contact,
            robot_floor=base.robot_floor,
            max_speed=base.max_speed,
        )
    )
    return robot


def test_second_model_facts(robot, other):
    assert other.joint_names == tuple("x_" + j for j in robot.joint_names)
    assert other.dim == 10 and np.array_equal(other.stand, robot.stand)
    assert np.allclose(other.lower, robot.lower, atol=1e-5)  # to_xml writes 6 digits


def test_second_model_kinematics_is_its_own(robot, other):
    """The chain comes from the loaded file: the soles are 1 cm lower than the shipped model's,
    and agree with MuJoCo's sites of the modified model."""
    rng = np.random.default_rng(1)
    q = other.stand + rng.uniform(-0.2, 0.2, (5, 10))
    kin = Kinematics(other)
    feet = kin.foot_poses(q)
    shipped = Kinematics(robot).foot_poses(q)
    d = mujoco.MjData(other.model)
    for i in range(len(q)):
        d.qpos[:] = other.qpos(other.full(q[i]))
        mujoco.mj_kinematics(other.model, d)
        for side in (Support.LEFT, Support.RIGHT):
            got = feet[side][i, :3, 3].numpy()
            assert np.abs(got - d.site_xpos[other.sites[side]]).max() < 1e-6
            assert np.abs(got - shipped[side][i, :3, 3].numpy()).max() > 0.5 * SHANK


def test_second_model_rollout_and_ik(other):
    ev = RolloutEvaluator(other, RolloutConfig(nthread=1))
    try:
        q = other.stand[None]
        res = ev.evaluate(q, q)
        assert res.reasons == ["ok"] and res.support == [Support.DOUBLE]
        assert res.stances == [Support.LEFT]
        assert np.abs(res.end_q - other.stand).max() < 0.05
    finally:
        ev.close()
    ik = LegIK(other)
    target = ik.sole_positions(other.stand)
    target[1, 2] += 0.01  # lift the right sole 1 cm
    sol = ik.solve(target, other.stand)
    assert np.abs(ik.sole_positions(sol) - target).max() < 1e-6


def test_facts_come_from_the_model(robot):
    m = robot.model
    assert robot.dim == len(robot.planning_joints) == 10
    # the sole rectangle is the sole geom's half-size
    assert np.array_equal(robot.sole_half["l"], m.geom("l_sole_g").size[:2])
    assert np.array_equal(robot.sole_half[Support.RIGHT], m.geom("r_sole_g").size[:2])
    # the servo gain is kp / kv of the actuators; the clamp is the spec's
    assert np.all(robot.servo_gain == P_GAIN) and robot.max_speed == MAX_SPEED
    # standing pose is the MJCF's stand keyframe, = leg_pose of the documented angles
    stand = np.array(leg_pose(0.35, 0.7, -0.06, "l") + leg_pose(0.35, 0.7, 0.06, "r"))
    assert np.array_equal(robot.stand, stand)
    key = m.key("stand")
    placed = robot.place_on_foot(robot.stand, "l").qpos
    assert np.abs(key.qpos - placed).max() < 1e-7
    assert np.array_equal(key.ctrl, robot.full(robot.stand))
    # state offsets: mjtState layout, not literals
    assert state_offset(m, mujoco.mjtState.mjSTATE_QPOS) == 1
    assert state_offset(m, mujoco.mjtState.mjSTATE_QVEL) == 1 + m.nq
    d = mujoco.MjData(m)
    d.qpos[:] = placed
    d.qvel[:] = np.arange(m.nv)
    st = np.empty(mujoco.mj_stateSize(m, FULL))
    mujoco.mj_getState(m, d, st, FULL)
    ev = RolloutEvaluator(robot, RolloutConfig(nthread=1))
    try:
        assert st[ev._col_z] == placed[2]
        assert np.array_equal(st[ev._col_q], placed[robot.qpos_index[robot.planning_index]])
        assert np.array_equal(st[ev._col_v], np.arange(6, m.nv))
    finally:
        ev.close()


def test_menagerie_conventions():
    """Named childclass defaults, a stand keyframe in the XML, and the home key at q = 0."""
    xml = SCENE_XML.with_name("khr2hv.xml").read_text()
    assert '<default class="khr2hv">' in xml and 'childclass="khr2hv"' in xml
    assert '<key name="stand"' in xml and '<key name="home"' in xml


# --- Support: one type, one threshold family -------------------------------------------------


def test_support_one_vocabulary(robot, evaluator):
    kin = Kinematics(robot)
    placed = robot.place_on_foot(robot.stand)
    _, sup = kin.support_margin(robot.stand[None], "l")
    res = evaluator.evaluate(robot.stand[None], robot.stand[None])
    for s in (placed.stance, placed.support, sup[0], res.support[0], res.stances[0]):
        assert isinstance(s, Support)
    assert placed.stance is Support.LEFT and placed.support is Support.DOUBLE
    assert sup == [Support.DOUBLE] and res.support == [Support.DOUBLE]
    assert Support.parse("l") is Support.LEFT and Support.LEFT == "left"
    assert Support.of(False, False) is Support.NONE
    with pytest.raises(InvalidConfigurationError):
        Support.side("double")


def test_support_one_threshold_family(robot):
    """Placement and kinematics decide double support by the same measure (every corner of the
    other sole within SupportThresholds.height): the old placement used 2 mm on the centre."""
    kin = Kinematics(robot)
    # lift the right foot ~3 mm: between the old 2 mm (placement) and 4 mm (kinematics)
    lo, hi = 0.0, 0.3
    for _ in range(40):
        mid = (lo + hi) / 2
        q = np.array(
            leg_pose(0.35, 0.7, -0.06, "l") + leg_pose(0.35 + mid, 0.7 + 2 * mid, 0.06, "r")
        )
        z = robot.place_on_foot(q, "l").other_sole_z
        lo, hi = (mid, hi) if z < 3e-3 else (lo, mid)
    placed = robot.place_on_foot(q, "l")
    assert 2e-3 < placed.other_sole_z < 4e-3
    _, sup = kin.support_margin(q[None], "l")
    assert placed.support == sup[0]
    strict = Robot(spec(), support=SupportThresholds(height=1e-3))
    assert strict.place_on_foot(q, "l").support is Support.LEFT
    assert Kinematics(strict).support_margin(q[None], "l")[1] == [Support.LEFT]


def test_rollout_result_is_numpy(robot, evaluator):
    res = evaluator.evaluate(robot.stand[None], robot.stand[None])
    assert isinstance(res.valid, np.ndarray) and res.valid.dtype == bool


def test_rollout_force_threshold_is_the_family(robot):
    cfg = RolloutConfig(nthread=1, support=SupportThresholds(force=1e3))  # no sole carries 1 kN
    ev = RolloutEvaluator(robot, cfg)
    try:
        res = ev.evaluate(robot.stand[None], robot.stand[None])
        assert res.support == [Support.NONE] and res.reasons == ["support lost"]
    finally:
        ev.close()


# --- fault injection (issue 13, robots) -------------------------------------------------------


def test_motion_time_below_one_step_is_refused(robot):
    for settle in (0.25, 0.001):  # the old code: silently no ramp, or IndexError at 0 steps
        with pytest.raises(InvalidConfigurationError, match="less than one timestep"):
            RolloutEvaluator(robot, RolloutConfig(motion_time=0.001, settle_time=settle, nthread=1))


def test_huge_motion_time_is_refused_before_allocating(robot):
    with pytest.raises(InvalidConfigurationError, match="max_steps"):
        RolloutEvaluator(robot, RolloutConfig(motion_time=1e5, nthread=1))


def test_start_state_is_validated(robot, evaluator):
    q = robot.stand[None]
    n = mujoco.mj_stateSize(robot.model, FULL)
    with pytest.raises(InvalidConfigurationError, match=r"start_state must have shape \(1, "):
        evaluator.evaluate(q, q, start_state=np.zeros((1, n - 1)))
    bad = np.zeros((1, n))
    bad[0, 5] = np.nan
    with pytest.raises(InvalidConfigurationError, match=r"start_state\[0\] is not finite"):
        evaluator.evaluate(q, q, start_state=bad)


def test_start_state_stance_is_the_lower_sole(robot, evaluator):
    """With a start state nobody placed the robot: the stance is the lower sole of that state,
    not a hard-coded "l"."""
    m = robot.model
    lift_left = np.array(leg_pose(0.6, 1.2, -0.06, "l") + leg_pose(0.35, 0.7, 0.06, "r"))
    d = mujoco.MjData(m)
    d.qpos[:] = robot.place_on_foot(lift_left, "r").qpos
    st = np.empty((1, mujoco.mj_stateSize(m, FULL)))
    mujoco.mj_getState(m, d, st[0], FULL)
    res = evaluator.evaluate(lift_left[None], lift_left[None], start_state=st)
    assert res.stances == [Support.RIGHT]


def test_kinematics_refuses_nan_and_bad_shapes(robot):
    kin = Kinematics(robot)
    q = robot.stand.copy()
    q[3] = np.nan
    with pytest.raises(InvalidConfigurationError, match=r"q\[0, 3\] is not finite"):
        kin.com(q)
    with pytest.raises(InvalidConfigurationError, match="shape"):
        kin.foot_poses(np.zeros((2, 7)))
