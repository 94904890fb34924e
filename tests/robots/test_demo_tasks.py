"""The Task value object, the walk task and the demonstration families."""

import json

import numpy as np
import pytest

from robots import RobotError
from robots.demonstrations import (
    FAMILIES,
    MOTIONS,
    TARGETS,
    TASKS,
    Task,
    TaskTarget,
    as_task,
    diagnose,
    generate_family,
    load_demonstrations,
    load_family,
    save,
)
from robots.demonstrations.data import DATA_DIR, FAMILY_DIR

# ------------------------------------------------------------------------------------- Task


@pytest.mark.parametrize("name", list(MOTIONS))
def test_shipped_tasks(name):
    t = Task.shipped(name)
    assert t.name == name and t.motion is MOTIONS[name] and t.target is TARGETS[name]
    assert t.end_support == MOTIONS[name].end_support
    np.testing.assert_array_equal(t.start, t.demonstrations.original[0])
    np.testing.assert_array_equal(t.goal, t.demonstrations.original[-1])
    assert (t.generator is not None) == (name in FAMILIES)


def test_as_task_takes_a_task_a_name_or_a_path(tmp_path):
    t = Task.shipped("kick")
    assert as_task(t) is t
    assert as_task("kick").name == "kick"
    from_path = as_task(DATA_DIR / "kick.json")
    assert from_path.motion == TASKS["kick"] and from_path.target is None
    d = load_demonstrations("step")
    d.metadata = {}
    mine = as_task(save(d, tmp_path / "mine.json"))
    assert mine.name == "step" and mine.motion is None and mine.end_support is None


def test_task_target_checks_its_fields():
    t = TARGETS["backstep"]
    np.testing.assert_allclose(t.displacement(0.03), [-0.03, 0, 0])
    with pytest.raises(RobotError, match=r"swing_foot must be one of \('l', 'r'\); got 'x'"):
        TaskTarget("x", "r", "double", "p")
    with pytest.raises(RobotError, match="both 'l'"):
        TaskTarget("l", "l", "double", "p")
    with pytest.raises(RobotError, match="end_support must be one of"):
        TaskTarget("l", "r", "none", "p")
    with pytest.raises(RobotError, match="unit vector"):
        TaskTarget("l", "r", "double", "p", direction=(1, 1, 0))
    with pytest.raises(RobotError, match="the target ends in 'right' support, the keyframes"):
        Task("t", load_demonstrations("step"), TASKS["step"], TARGETS["kick"])
    with pytest.raises(RobotError, match="demonstrations must be Demonstrations"):
        Task("t", "step.json")


# ------------------------------------------------------------------------------------- walk


def test_walk_is_two_steps_twice_as_long(robot):
    walk, step = load_demonstrations("walk"), load_demonstrations("step")
    assert [len(t) for t in walk.trajectories] == [249] * 3
    assert 1.8 <= len(walk.original) / len(step.original) <= 2.2
    half = 120  # the first step has ended at 0.6 s
    for i, traj in enumerate(walk.trajectories):
        on_right = diagnose(robot, traj, walk.dt, stance="r")
        on_left = diagnose(robot, traj, walk.dt, stance="l")
        first = on_right.left_sole[half, 0] - on_right.left_sole[0, 0]
        assert 0.03 < first < 0.05, (i, first)  # the left foot steps ~4 cm forward
        assert on_right.left_sole[:half, 2].max() > 0.01  # lifted
        ahead = on_left.right_sole[-1, 0] - on_left.right_sole[half, 0]
        assert 0.05 < ahead < 0.07, (i, ahead)  # the right foot swings ~6 cm past it
        assert on_left.right_sole[half:, 2].max() > 0.01
        assert on_left.right_sole[-1, 0] > 0.01  # and ends ahead of the left foot
        assert "left" in on_left.support[half:] and on_left.support[-1] == "double"


# --------------------------------------------------------------------------------- families


@pytest.mark.parametrize("task", list(FAMILIES))
def test_family_metadata_and_spread(task):
    fam = load_family(task)
    spec = FAMILIES[task]
    p = fam.parameter
    assert p["name"] == spec.parameter and p["unit"] == "m"
    values = np.array(fam.parameters)
    assert len(values) >= 5 and np.all(np.diff(values) > 0)
    assert values.max() - values.min() >= 0.03
    assert spec.nominal in fam.parameters
    lo, hi = p["feasible"]
    assert lo <= values.min() and values.max() <= hi
    measured = np.array(p["measured_m"]) * (-1 if task == "backstep" else 1)
    assert np.all(np.diff(measured) > 0), measured  # the foot really goes farther
    assert len(fam.keyframes) == len(values) and fam.labels[0].startswith(spec.parameter)
    assert {len(t) for t in fam.trajectories} == {round(TASKS[task].duration / 0.005) + 1}


@pytest.mark.parametrize("task", list(FAMILIES))
def test_family_at_the_nominal_value_is_the_shipped_original(task):
    spec = FAMILIES[task]
    assert spec.motion(spec.nominal) == TASKS[task]
    fam = load_family(task)
    traj = fam.trajectories[fam.parameters.index(spec.nominal)]
    err = np.abs(traj - load_demonstrations(task).original).max()
    assert err < 1e-9, err


def test_family_names_and_errors(robot, tmp_path):
    assert load_family(FAMILY_DIR / "kick.json").task == "kick"
    with pytest.raises(RobotError, match="no family for task 'walk'"):
        generate_family(robot, "walk")
    with pytest.raises(RobotError, match=r"step_length=0.07 m fails: IK"):
        generate_family(robot, "step", values=(0.07,))


@pytest.mark.slow
@pytest.mark.parametrize("task", list(FAMILIES))
def test_families_regenerate_to_1e_9_every_transition_valid(robot, evaluator, task):
    fresh = generate_family(robot, task, evaluator=evaluator)  # raises on an invalid transition
    shipped = load_family(task)
    assert fresh.parameters == shipped.parameters
    for a, b in zip(fresh.trajectories, shipped.trajectories, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    assert json.loads(json.dumps(fresh.metadata)) == shipped.metadata
    for v, traj in zip(shipped.parameters, shipped.trajectories, strict=True):
        res = evaluator.evaluate(traj[:-1], traj[1:])
        assert res.valid.all(), (task, v, sorted(set(res.reasons)))
        assert res.support[-1] == MOTIONS[task].end_support, (task, v)
