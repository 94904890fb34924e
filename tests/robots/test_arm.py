"""The arm: assets and DH kinematics, tool IK, the evaluator, the tasks' constraints and the
shipped demonstrations."""

import importlib.util
import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest
import torch

from robots.arm import (
    ASSETS,
    DH,
    JOINTS,
    Arm,
    ArmEvaluator,
    ArmEvaluatorConfig,
    IKConfig,
    ToolIK,
    dh_forward,
    load,
)
from robots.arm.demonstrations import (
    DEMO_LIMITS,
    evaluator_for,
    load_demonstrations,
    play,
)
from robots.arm.tasks import CARRY, TASKS, WIPE, densify, table_top, tool_rotation, violation
from robots.demonstrations import DemonstrationFormatError, read
from robots.exceptions import InvalidConfigurationError, RobotError

# arm.md's limits: (lower, upper) [rad]
LIMITS = [(-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
          (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973)]  # fmt: skip


@pytest.fixture(scope="module")
def arm():
    return load()


def _random_q(arm: Arm, rng, n: int) -> np.ndarray:
    return arm.lower + rng.random((n, 7)) * (arm.upper - arm.lower)


# ----------------------------------------------------------------------------------- assets


def test_layout_and_generator():
    for name in ("arm.xml", "scene.xml", "README.md", "LICENSE", "make_arm.py"):
        assert (ASSETS / name).is_file(), name
    spec = importlib.util.spec_from_file_location("make_arm", ASSETS / "make_arm.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert (ASSETS / "arm.xml").read_text() == gen.model_xml()
    assert (ASSETS / "scene.xml").read_text() == gen.scene_xml()


def test_published_figures(arm):
    m = arm.model
    assert arm.joint_names == JOINTS
    np.testing.assert_array_equal(np.c_[arm.lower, arm.upper], LIMITS)
    np.testing.assert_array_equal(arm.home, [0, -0.785, 0, -2.356, 0, 1.571, 0.785])
    link = [m.body(f"link{i}").id for i in range(1, 8)]
    mass = m.body_subtreemass[link[0]]
    assert 18 <= mass <= 19, mass
    for i, b in enumerate(link):
        lo, hi = (2.7, 4.97) if i < 4 else (1.2, 3.5)
        assert lo <= m.body_mass[b] <= hi, (i + 1, m.body_mass[b])
    kp = m.actuator_gainprm[:, 0]
    np.testing.assert_array_equal(kp, [4500] * 4 + [2000] * 3)
    np.testing.assert_allclose(m.actuator_ctrlrange, m.jnt_range, rtol=0, atol=1e-15)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.site("flange").xpos, [0.307, 0, 0.590], atol=1e-3)
    assert d.ncon == 0, [(m.geom(c.geom[0]).name, m.geom(c.geom[1]).name) for c in d.contact]


def test_mjcf_frames_equal_the_dh_table(arm):
    """Every link frame, the flange and the tool site against Craig's modified DH, to 1e-9."""
    m, d = arm.model, mujoco.MjData(arm.model)
    rng = np.random.default_rng(1)
    worst = 0.0
    for q in _random_q(arm, rng, 200):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        frames = dh_forward(q)
        for i in range(7):
            b = m.body(f"link{i + 1}").id
            worst = max(worst, np.abs(d.xpos[b] - frames[i, :3, 3]).max())
            worst = max(worst, np.abs(d.xmat[b].reshape(3, 3) - frames[i, :3, :3]).max())
        fl = frames[7]
        worst = max(worst, np.abs(d.site("flange").xpos - fl[:3, 3]).max())
        worst = max(worst, np.abs(d.site("flange").xmat.reshape(3, 3) - fl[:3, :3]).max())
        tip = fl[:3, 3] + 0.10 * fl[:3, 2]
        worst = max(worst, np.abs(d.site("tool").xpos - tip).max())
    assert worst < 1e-9, worst
    assert len(DH) == 7


def test_dh_forward_rejects_bad_shape():
    with pytest.raises(InvalidConfigurationError, match=r"shape \(7,\)"):
        dh_forward(np.zeros(6))


# ----------------------------------------------------------------------------------- IK


def test_ik_reaches_the_target_nearest_home(arm):
    ik = ToolIK(arm)
    rot = tool_rotation(arm)
    target = np.array([0.45, 0.12, 0.08])
    q = ik.solve(target, rot, arm.home)
    p, r = arm.tool_pose(q)
    assert np.abs(p - target).max() < 1e-9
    assert np.abs(r - rot).max() < 1e-9
    # the redundancy is resolved: from another seed the same configuration
    q2 = ik.solve(target, rot, q + 0.05)
    assert np.abs(q2 - q).max() < 1e-6, np.abs(q2 - q).max()


def test_ik_refuses_an_unreachable_target(arm):
    ik = ToolIK(arm, IKConfig(max_iter=100))
    with pytest.raises(RobotError, match="did not converge"):
        ik.solve([2.0, 0.0, 0.5], tool_rotation(arm), arm.home)
    with pytest.raises(InvalidConfigurationError, match="null_gain"):
        IKConfig(null_gain=0)


# ----------------------------------------------------------------------------------- evaluator


def _query(arm, name: str, i: int = 0):
    qu = load_demonstrations(name).metadata["queries"][i]
    return np.array(qu["start"]), np.array(qu["goal"])


def test_obstacle_edge_is_refused_and_resolution_matters(arm):
    start, goal = _query(arm, "carry")
    ev = ArmEvaluator(arm)
    res = ev.evaluate(torch.tensor(start[None]), torch.tensor(goal[None]))
    assert not bool(res.valid[0])
    assert res.reasons[0].startswith("collision: ") and "obstacle" in res.reasons[0]
    # both ends are free: only the checks between them find the obstacle
    assert ev.evaluate(np.stack([start, goal]), np.stack([start, goal])).reasons == ["ok", "ok"]
    coarse = ArmEvaluator(arm, ArmEvaluatorConfig(resolution=10.0))
    assert coarse.evaluate(start[None], goal[None]).reasons == ["ok"]
    n = len(ev.edge_points(start, goal))
    assert n == math.ceil(np.abs(goal - start).max() / 0.02) + 1
    assert np.abs(np.diff(ev.edge_points(start, goal), axis=0)).max() <= 0.02 + 1e-12


def test_free_edge_passes_and_self_collision_is_refused(arm):
    ev = ArmEvaluator(arm)
    q1 = arm.home.copy()
    q1[0] += 0.3
    res = ev.evaluate(arm.home[None], q1[None])
    assert res.valid.tolist() == [True] and res.reasons == ["ok"]
    # bending the wrist to its lower limit folds the tool onto the forearm
    folded = arm.home.copy()
    folded[5] = arm.lower[5]
    assert ev.evaluate(arm.home[None], folded[None]).reasons == ["collision: link5/pad"]


def test_joint_limits_and_bad_input_are_refused(arm):
    ev = ArmEvaluator(arm)
    bad = arm.home.copy()
    bad[3] = 0.0  # joint 4's upper limit is -0.0698
    nan = arm.home.copy()
    nan[2] = np.nan
    res = ev.evaluate(np.stack([arm.home, bad]), np.stack([bad, nan]))
    assert res.valid.tolist() == [False, False]
    assert res.reasons[0] == (
        "q_to rejected: joint joint4=0.0000 rad is outside its limits [-3.0718, -0.0698]"
    )
    assert res.reasons[1].startswith("q_from rejected: joint joint4")
    assert ev.evaluate(arm.home[None], nan[None]).reasons == [
        "q_to rejected: joint3 is not finite (nan)"
    ]
    with pytest.raises(InvalidConfigurationError, match=r"\(B, 7\)"):
        ev.evaluate(arm.home, arm.home)
    with pytest.raises(InvalidConfigurationError, match="resolution must be > 0; got 0"):
        ArmEvaluatorConfig(resolution=0)
    with pytest.raises(InvalidConfigurationError, match="no geom named 'sponge'"):
        ArmEvaluator(arm, ArmEvaluatorConfig(allowed_contacts=(("sponge", "table"),)))


def test_servo_rollout_judges_in_physics(arm):
    q1 = arm.home.copy()
    q1[0] += 0.3
    servo = ArmEvaluator(arm, ArmEvaluatorConfig(servo=True))
    assert servo.evaluate(arm.home[None], q1[None]).reasons == ["ok"]
    traj = servo.rollout_trajectory(arm.home, q1)
    assert np.abs(traj[-1] - q1).max() < servo.config.settle_tol
    # the servos lag: cut the hold short and the arm has not arrived
    short = ArmEvaluator(arm, ArmEvaluatorConfig(servo=True, settle_time=0.002))
    assert short.evaluate(arm.home[None], q1[None]).reasons == ["did not settle"]


def test_wipe_pad_may_touch_the_table_only_through_its_allowance(arm):
    d = load_demonstrations("wipe")
    traj = d.trajectories[0]
    strict = ArmEvaluator(arm)
    reasons = set(strict.evaluate(traj[:-1], traj[1:]).reasons)
    assert "collision: table/pad" in reasons
    assert set(evaluator_for(arm, WIPE).evaluate(traj[:-1], traj[1:]).reasons) == {"ok"}
    # the allowance has a depth: a pad pushed 2 cm into the table is a collision
    ik = ToolIK(arm)
    q = ik.solve([0.4, 0.1, table_top(arm) - 0.02], tool_rotation(arm), arm.home)
    assert evaluator_for(arm, WIPE).evaluate(q[None], q[None]).reasons == ["collision: table/pad"]


# ----------------------------------------------------------------------------------- tasks


def test_constraint_functions(arm):
    # joint 6 is perpendicular to the tool axis: turning it by 0.1 rad tilts the tool 0.1 rad
    q = arm.home.copy()
    assert violation(arm, CARRY, q[None]).max() < 1e-6
    q[5] += 0.1
    assert violation(arm, CARRY, q[None]).max() == pytest.approx(math.degrees(0.1), abs=1e-9)
    # joint 7 turns the tool about its own axis: no tilt, but an orientation error for wipe
    q = arm.home.copy()
    q[6] += 0.1
    assert violation(arm, CARRY, q[None]).max() < 1e-6
    ik = ToolIK(arm)
    on = ik.solve([0.4, 0.1, table_top(arm)], tool_rotation(arm), arm.home)
    above = ik.solve([0.4, 0.1, table_top(arm) + 0.01], tool_rotation(arm), arm.home)
    v = violation(arm, WIPE, np.stack([on, above]), np.inf)
    np.testing.assert_allclose(v.values["height_mm"], [0, 10], atol=1e-6)
    assert v.max("orientation_deg") < 1e-6
    turned = on.copy()
    turned[6] += 0.1
    w = violation(arm, WIPE, turned[None])
    assert w.max("orientation_deg") == pytest.approx(math.degrees(0.1), abs=1e-6)


def test_densify_keeps_the_resolution():
    path = np.array([[0.0] * 7, [0.1] + [0.0] * 6, [0.1, 0.5] + [0.0] * 5])
    q = densify(path, 0.02)
    assert np.abs(np.diff(q, axis=0)).max() <= 0.02 + 1e-12
    assert len(q) == 1 + 5 + 25
    np.testing.assert_array_equal(q[[0, 5, -1]], path)


# ----------------------------------------------------------------------------------- demos


@pytest.mark.parametrize("name", sorted(TASKS))
def test_shipped_demonstrations(arm, name):
    t = TASKS[name]
    d = load_demonstrations(name)
    assert d.joint_names == JOINTS and d.metadata["robot"] == "arm"
    assert len(d.trajectories) == len(t.strokes) == 3
    ev = evaluator_for(arm, t)
    for traj in d.trajectories:
        assert set(ev.evaluate(traj[:-1], traj[1:]).reasons) == {"ok"}
        v = violation(arm, t, traj, np.inf)
        for q, limit in DEMO_LIMITS.items():
            if q in v.values:
                assert v.max(q) <= limit, (q, v.max(q))
    queries = d.metadata["queries"]
    assert 3 <= len(queries) <= 5
    for qu in queries:
        s, g = np.array(qu["start"]), np.array(qu["goal"])
        assert ev.evaluate(np.stack([s, g]), np.stack([s, g])).reasons == ["ok", "ok"]
        assert ev.evaluate(s[None], g[None]).reasons[0].startswith("collision")  # go around
        assert violation(arm, t, np.stack([s, g]), np.inf).max() < 1e-6


def test_demonstrations_are_regenerated_by_the_recorder(arm):
    d = load_demonstrations("carry")
    traj = play(arm, CARRY, CARRY.strokes[0])
    assert traj.shape == d.trajectories[0].shape
    assert np.abs(traj - d.trajectories[0]).max() < 1e-9


def test_arm_file_is_refused_as_a_humanoid_file():
    """A file is validated against the robot its metadata names: the arm's, not the humanoid's
    (whose joints, asked for explicitly, refuse it)."""
    from robots.arm.demonstrations import DATA_DIR
    from robots.demonstrations.data import robot_joints

    with pytest.raises(DemonstrationFormatError, match="joint_names"):
        read(DATA_DIR / "carry.json", joint_names=robot_joints("khr2hv"))
    assert read(DATA_DIR / "carry.json").joint_names == JOINTS
    assert read(DATA_DIR / "carry.json", joint_names=JOINTS).task == "carry"


# ------------------------------------------------------------------ exported trajectories


def test_exported_trajectory_replays_the_execution(arm, tmp_path):
    """`mrrt execute --export` of an arm path: the servo targets written and read back
    execute as the path does, to the bit; an edited target is judged, not ignored."""
    from robots.arm.execution import execute, execute_trajectory, timed_trajectory
    from robots.sim import ExecutionConfig, load_trajectory, save_trajectory

    d = load_demonstrations("carry")
    path = d.trajectories[2][:24:3]  # a sixth of the outer loop, clear of the obstacle
    cfg = ExecutionConfig()
    ev = evaluator_for(arm, CARRY)
    tr = timed_trajectory(arm, path, cfg)
    assert tr.joint_names == JOINTS and tr.dt == arm.model.opt.timestep
    np.testing.assert_array_equal(tr.targets[[0, -1]], path[[0, -1]])
    back = load_trajectory(save_trajectory(tr, tmp_path / "t.csv")[0])
    a, b = execute(arm, path, cfg, ev, CARRY), execute_trajectory(arm, back, ev, CARRY)
    assert a.valid and b.valid
    np.testing.assert_array_equal(a.qpos, b.qpos)
    q = CARRY.plane_point(arm, (0.0, 0.0))  # the obstacle's centre: the tool inside it
    inside = ToolIK(arm).solve(q + np.array([0.0, 0.0, 0.02]), tool_rotation(arm), path[0])
    k = len(back.time) // 2
    targets = back.targets.copy()
    targets[k:] = inside
    bad = execute_trajectory(arm, replace(back, targets=targets), ev, CARRY)
    assert not bad.valid and bad.reason.startswith(("collision", "speed limit"))
