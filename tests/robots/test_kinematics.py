"""pytorch-kinematics agrees with MuJoCo; the one compatibility fix is still needed and works."""

import mujoco
import numpy as np
import pytest

from robots import Kinematics
from robots.khr2hv import ASSETS
from robots.sim._pk_compat import build_chain, build_chain_unpatched


@pytest.fixture(scope="module")
def kin(robot):
    return Kinematics(robot)


def test_foot_positions_and_com_match_mujoco(robot, kin):
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, (1000, 17))
    poses, com = kin.foot_poses(q), kin.com(q)
    m, d = robot.model, mujoco.MjData(robot.model)
    err_foot = err_com = err_rot = 0.0
    for i in range(1000):
        d.qpos[:] = 0
        d.qpos[3] = 1
        d.qpos[7:] = q[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for s in "lr":
            err_foot = max(
                err_foot, np.abs(poses[s][i, :3, 3].numpy() - d.site(f"{s}_sole").xpos).max()
            )
            err_rot = max(
                err_rot,
                np.abs(poses[s][i, :3, :3].numpy() - d.site(f"{s}_sole").xmat.reshape(3, 3)).max(),
            )
        err_com = max(err_com, np.abs(com[i].numpy() - d.subtree_com[1]).max())
    assert err_foot < 1e-6, err_foot
    assert err_com < 1e-6, err_com
    assert err_rot < 1e-9, err_rot


def test_placed_poses_match_place_on_foot(robot, kin):
    rng = np.random.default_rng(1)
    q = robot.stand + rng.uniform(-0.1, 0.1, (20, 10))
    m, d = robot.model, mujoco.MjData(robot.model)
    poses = kin.foot_poses(q, stance="r")
    com = kin.com(q, stance="r")
    for i in range(20):
        d.qpos[:] = robot.place_on_foot(q[i], "r").qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        assert np.abs(poses["l"][i, :3, 3].numpy() - d.site("l_sole").xpos).max() < 1e-6
        assert np.abs(com[i].numpy() - d.subtree_com[1]).max() < 1e-6


def test_support_margin_sign(robot, kin):
    margin, support = kin.support_margin(robot.stand[None], "l")
    assert support == ["double"] and margin[0] > 0.02
    # lift the right foot without shifting the weight: the CoM is outside the left sole
    from robots import leg_pose

    q = np.array(leg_pose(0.35, 0.7, -0.06, "l") + leg_pose(0.6, 1.2, 0.06, "r"))
    margin, support = kin.support_margin(q[None], "l")
    assert support == ["left"] and margin[0] < 0


def test_compat_fix_still_needed():
    """Under mujoco 4 the unpatched parser fails (if this fails, pytorch-kinematics parses
    mujoco 4 hinges itself: drop sim/_pk_compat); under mujoco 3 it works."""
    from packaging.version import Version

    xml = (ASSETS / "khr2hv.xml").read_text()
    if Version(mujoco.__version__) >= Version("4"):
        with pytest.raises(KeyError):
            build_chain_unpatched(xml, body="torso")
    else:
        assert len(build_chain_unpatched(xml, body="torso").get_joint_parameter_names()) == 17


def test_dependency_range_is_what_the_tests_assume():
    """pyproject must not allow a mujoco the tests were not written for (3.x lacks the contact
    sensors of scene.xml, and the compat test above assumes 4)."""
    from pathlib import Path

    import tomllib
    from packaging.requirements import Requirement

    root = Path(__file__).resolve().parents[2]
    deps = tomllib.loads((root / "pyproject.toml").read_text())["project"]["dependencies"]
    req = next(Requirement(d) for d in deps if Requirement(d).name == "mujoco")
    assert mujoco.__version__ in req.specifier
    assert not req.specifier.contains("3.2.0") and not req.specifier.contains("5.0.0")


def test_compat_fix_works_and_restores_the_map():
    import pytorch_kinematics.mjcf as pk_mjcf

    before = dict(pk_mjcf.JOINT_TYPE_MAP)
    chain = build_chain((ASSETS / "khr2hv.xml").read_text(), body="torso")
    assert len(chain.get_joint_parameter_names()) == 17
    assert dict(pk_mjcf.JOINT_TYPE_MAP) == before
