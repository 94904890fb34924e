"""The robot registry: a robot is data. Both shipped robots plan and execute through the same
functions (prepare_task, the driver's evaluator, run_trial with execution); tasks, files,
setups, records and checkpoints name their robot; old files without one are the default's."""

import json

import numpy as np
import pytest

from robots import RobotError
from robots.demonstrations import Task, as_task
from robots.demonstrations.data import DemonstrationFormatError, Demonstrations, read, save
from robots.experiments.trial import (
    PlannerSettings,
    TaskSetup,
    prepare_task,
    run_trial,
    task_driver,
)
from robots.registry import RobotRegistry, registry
from robots.sim import ExecutionConfig
from torchmanifold import LSMLConfig, read_metadata

TINY_LSML = LSMLConfig(manifold_dim=2, n_iter=3, n_restarts=1, n_centres=20)
"""A rough but real manifold, trained in a fraction of a second."""


def _small(task: str) -> Task:
    """A shipped task's first two demonstrations, every third sample (metadata kept)."""
    d = as_task(task).demonstrations
    trajs = [np.asarray(t)[::3] for t in d.trajectories[:2]]
    return Task(task, Demonstrations(d.task, d.joint_names, 3 * d.dt, trajs, d.metadata))


def test_registry_lists_both_robots_and_their_tasks():
    reg = registry()
    assert set(reg.names) == {"khr2hv", "arm"} and reg.default == "khr2hv"
    shipped = reg.shipped_tasks()
    assert shipped["step"] == "khr2hv" and shipped["carry"] == shipped["wipe"] == "arm"
    assert reg.driver("arm").fixed_base and not reg.driver("khr2hv").fixed_base
    with pytest.raises(RobotError, match="unknown robot 'nao'"):
        reg.driver("nao")


def test_a_registry_file_with_a_bad_entry_is_refused_naming_it(tmp_path):
    p = tmp_path / "robots.toml"
    p.write_text('default = "x"\n[robots.x]\ndriver = "nocolon"\n')
    with pytest.raises(RobotError, match="robots.x.driver"):
        RobotRegistry.from_file(p)
    p.write_text('default = "y"\n[robots.x]\ndriver = "a:b"\n')
    with pytest.raises(RobotError, match="default robot 'y'"):
        RobotRegistry.from_file(p)


def test_tasks_name_their_robot_and_old_files_are_the_default_robots():
    step = as_task("step")
    assert step.robot == "khr2hv" and "robot" not in step.demonstrations.metadata
    assert as_task("carry").robot == as_task("wipe").robot == "arm"
    assert task_driver("carry").planning_joints == as_task("carry").demonstrations.joint_names


def test_a_file_naming_an_unknown_robot_is_refused(tmp_path):
    d = as_task("carry").demonstrations
    p = save(d, tmp_path / "c.json")
    raw = json.loads(p.read_text())
    raw["metadata"]["robot"] = "nao"
    p.write_text(json.dumps(raw))
    with pytest.raises(DemonstrationFormatError, match="metadata.robot.*unknown robot 'nao'"):
        read(p)


def test_arm_file_is_validated_against_the_arms_joints(tmp_path):
    """Without joint_names, a file is checked against its own robot's joints: an arm file
    whose metadata is removed reads as the humanoid's and is refused."""
    d = as_task("carry").demonstrations
    assert read(save(d, tmp_path / "ok.json")).joint_names == d.joint_names
    raw = json.loads((tmp_path / "ok.json").read_text())
    del raw["metadata"]["robot"]
    (tmp_path / "bad.json").write_text(json.dumps(raw))
    with pytest.raises(DemonstrationFormatError, match="joint_names"):
        read(tmp_path / "bad.json")


def test_a_task_on_the_wrong_robot_is_refused(tmp_path, robot):
    with pytest.raises(RobotError, match="robot 'arm'"):
        prepare_task(_small("carry"), tmp_path, robot=robot, lsml=TINY_LSML)


@pytest.mark.parametrize("task", ["step", "carry"])
def test_plan_and_execute_through_the_same_functions(task, tmp_path):
    """Humanoid and arm: the registry's driver loads the robot and its evaluator, prepare_task
    trains the task's manifold, run_trial plans (cRRT and mRRT) and executes in physics."""
    drv = task_driver(task)
    robot = drv.load()
    setup = prepare_task(_small(task), tmp_path, robot=robot, lsml=TINY_LSML)
    assert setup.robot == drv.name and len(setup.start) == robot.dim == len(drv.planning_joints)
    assert TaskSetup.from_json(json.loads(json.dumps(setup.to_json()))) == setup
    assert read_metadata(setup.checkpoint)["extra"]["robot"] == drv.name
    ev = drv.evaluator(robot, task, None)
    try:
        for planner in ("cRRT", "mRRT"):
            rec = run_trial(setup, planner, 0, PlannerSettings(max_iterations=300), robot=robot,
                            evaluator=ev, execution=ExecutionConfig(compensate=False))  # fmt: skip
            assert rec["robot"] == drv.name and rec["success"], (planner, rec["stop_reason"])
            assert np.allclose(rec["path"][0], setup.start)
            assert isinstance(rec["executable"], bool) and rec["exec_reason"]
            assert rec["task_error_mm"] is not None
            if drv.fixed_base:  # the arm's tasks have a known constraint, measured on both
                assert set(rec["violation"]) == {"tilt_deg"} == set(rec["exec_violation"])
                assert set(setup.demo_violation) == {"tilt_deg"}
            else:
                assert "violation" not in rec and setup.demo_violation is None
    finally:
        getattr(ev, "close", lambda: None)()
