"""The shipped demonstrations: valid transitions, intended support, lengths, reproducibility."""

import json

import numpy as np
import pytest

from robots import RobotError
from robots.demonstrations import (
    MOTIONS,
    TASKS,
    diagnose,
    generate_all,
    load,
    plot_demonstrations,
    read,
)
from robots.demonstrations.data import DATA_DIR


@pytest.fixture(scope="module")
def demos():
    return {name: load(name) for name in MOTIONS}


@pytest.mark.parametrize("task", list(MOTIONS))
def test_every_transition_valid_and_intended_end_support(robot, evaluator, demos, task):
    for i, traj in enumerate(demos[task].trajectories):
        res = evaluator.evaluate(traj[:-1], traj[1:])
        bad = [(k, r) for k, r in enumerate(res.reasons) if r != "ok"]
        assert bad == [], f"{task} trajectory {i}: {bad[:5]}"
        assert res.support[-1] == MOTIONS[task].end_support, (task, i, res.support[-1])


@pytest.mark.parametrize("task", [t for t in MOTIONS if MOTIONS[t].paper_length is not None])
def test_lengths_within_20_percent_of_the_paper(demos, task):
    paper = MOTIONS[task].paper_length
    for traj in demos[task].trajectories:
        assert abs(len(traj) - paper) <= 0.2 * paper, (task, len(traj), paper)


@pytest.mark.parametrize("task", list(MOTIONS))
def test_three_distinct_trajectories_with_metadata(demos, task):
    d = demos[task]
    assert len(d.trajectories) == 3 and d.dt == 0.005
    assert d.joint_names[0] == "l_hip_roll" and len(d.joint_names) == 10
    for key in ("seed", "sigma_m", "n_perturbed", "tries", "rejected", "keyframes", "made_by"):
        assert key in d.metadata
    assert d.keyframes is not None and d.keyframes[0] == MOTIONS[task].keyframes
    assert d.keyframes[1] != d.keyframes[0] and d.keyframes[2] != d.keyframes[1]
    assert d.metadata["tries"] == 2 + len(d.metadata["rejected"])
    assert np.abs(d.trajectories[1] - d.trajectories[0]).max() > 0.01  # perturbed, not copies


@pytest.mark.parametrize("task", list(MOTIONS))
def test_start_and_goal_are_the_originals_ends(demos, task):
    d = demos[task]
    np.testing.assert_array_equal(d.start, d.original[0])
    np.testing.assert_array_equal(d.goal, d.original[-1])


def test_the_foot_actually_moves(robot, demos):
    """Step length and kick reach from the kinematics, robot placed on the right foot."""
    step = diagnose(robot, demos["step"].original, 0.005)
    back = diagnose(robot, demos["backstep"].original, 0.005)
    kick = diagnose(robot, demos["kick"].original, 0.005)
    assert step.left_sole[-1, 0] - step.left_sole[0, 0] > 0.03  # a few cm forward
    assert back.left_sole[-1, 0] - back.left_sole[0, 0] < -0.03
    assert kick.left_sole[-1, 2] > 0.02 and kick.left_sole[-1, 0] - kick.left_sole[0, 0] > 0.03
    assert step.support[0] == "double" and abs(step.left_sole[-1, 2]) < 3e-3  # back down
    assert kick.support[-1] == "right"


def test_com_over_the_stance_sole_while_the_foot_is_in_the_air(robot, demos):
    """Whenever the swing sole is clearly off the floor (> 5 mm), the CoM's ground projection
    lies inside the right sole. (Near touch-down the kinematic split into single and double
    support is blurred by servo compliance; the evaluator's physics judges those points.)"""
    for task in ("step", "kick", "backstep"):
        for i, traj in enumerate(demos[task].trajectories):
            dg = diagnose(robot, traj, 0.005)
            air = dg.left_sole[:, 2] > 0.005
            assert air.sum() > 10, (task, i)
            assert dg.margin[air].min() > 0, (task, i, dg.margin[air].min())


def test_regeneration_reproduces_the_shipped_files(robot, demos, tmp_path):
    fresh = generate_all(robot, seed=0)
    for task in MOTIONS:
        assert len(fresh[task].trajectories) == len(demos[task].trajectories)
        for a, b in zip(fresh[task].trajectories, demos[task].trajectories, strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
        assert json.loads(json.dumps(fresh[task].metadata)) == demos[task].metadata
        assert fresh[task].keyframes == demos[task].keyframes


def test_bad_files_are_rejected(tmp_path):
    (tmp_path / "x.json").write_text('{"format": "other"}')
    with pytest.raises(RobotError, match="not a demonstrations file"):
        read(tmp_path / "x.json")
    (tmp_path / "y.json").write_text("{ not json")
    with pytest.raises(RobotError, match="cannot read demonstrations"):
        read(tmp_path / "y.json")
    with pytest.raises(
        RobotError,
        match=r"unknown task 'run'; choose one of \['backstep', 'kick', 'step', 'walk'\]",
    ):
        load("run")


def test_shipped_files_exist():
    assert sorted(p.stem for p in DATA_DIR.glob("*.json")) == ["backstep", "kick", "step", "walk"]
    assert sorted(MOTIONS) == ["backstep", "kick", "step", "walk"]
    assert sorted(TASKS) == ["backstep", "kick", "step"]  # the paper's Table 1


def test_plot(robot, demos, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    fig = plot_demonstrations(robot, demos["kick"], tmp_path / "kick.png")
    assert (tmp_path / "kick.png").stat().st_size > 20_000
    assert len(fig.axes) == 4
