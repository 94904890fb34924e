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
    trains the task's manifold, run_trial plans (mRRT; cRRT goes through the same backend call)
    and executes in physics."""
    drv = task_driver(task)
    robot = drv.load()
    setup = prepare_task(_small(task), tmp_path, robot=robot, lsml=TINY_LSML)
    assert setup.robot == drv.name and len(setup.start) == robot.dim == len(drv.planning_joints)
    assert TaskSetup.from_json(json.loads(json.dumps(setup.to_json()))) == setup
    assert read_metadata(setup.checkpoint)["extra"]["robot"] == drv.name
    ev = drv.evaluator(robot, task, None)
    try:
        for planner in ("mRRT",):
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


def test_robot_spec_of_a_fixed_base_robot_needs_no_feet_nor_imu():
    """The arm's MJCF as a plain :class:`robots.sim.Robot`: joints, limits and rest pose from
    the model; no feet, no IMU; the floating base's tools refuse it by name."""
    from robots.arm import SCENE_XML, Arm
    from robots.exceptions import InvalidConfigurationError
    from robots.sim import Robot, RobotSpec, RolloutEvaluator

    drv = registry().driver("arm")
    spec = RobotSpec(SCENE_XML, drv.planning_joints, max_speed=2.175, stand_key="home")
    r = Robot(spec)
    arm = Arm()
    assert r.fixed_base and r.dim == 7 and r.sites is None and r.root_qpos is None
    assert np.array_equal(r.planning_lower, arm.lower) and np.array_equal(r.stand, arm.home)
    assert r.qpos(r.full(arm.home)).shape == (arm.model.nq,)
    with pytest.raises(InvalidConfigurationError, match="no feet"):
        r.place_on_foot(arm.home)
    with pytest.raises(InvalidConfigurationError, match="fixed-base"):
        RolloutEvaluator(r)
    with pytest.raises(InvalidConfigurationError, match="has no \\['gyro'\\]"):
        RobotSpec(SCENE_XML, drv.planning_joints, gyro="gyro", max_speed=1.0)
    with pytest.raises(InvalidConfigurationError, match="needs \\['left'"):
        RobotSpec(SCENE_XML, drv.planning_joints, root_body="base", max_speed=1.0)


FAST_FIT = ["--n-iter", "5", "--n-restarts", "1", "--n-centres", "20", "--stride", "3"]


def test_arm_through_the_cli_fit_plan_to_a_tool_target_and_execute(tmp_path, capsys):
    """`mrrt fit carry`, `mrrt plan --model --target X,Y,Z` (tool IK), `mrrt execute`: the same
    commands as the humanoid's, on the robot the demonstrations name."""
    from robots.arm import load
    from robots.arm.tasks import CARRY
    from robots.experiments.cli import main
    from robots.path_file import read_path

    model, path = tmp_path / "carry.safetensors", tmp_path / "carry.json"
    assert main(["fit", "carry", "-o", str(model), *FAST_FIT]) == 0
    assert read_metadata(model)["extra"]["robot"] == "arm"
    target = CARRY.plane_point(load(), (0.0, -0.17))  # the first query's goal, on the plane
    tgt = ",".join(f"{v:.6f}" for v in target)
    code = main(["plan", "--model", str(model), "--target", tgt, "-o", str(path),
                 "--max-iterations", "400"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0 and "solved by IK" in out and "tilt_deg" in out, out
    planned = read_path(path)
    assert planned.joint_names == registry().driver("arm").planning_joints
    assert planned.stance is None and planned.target == tuple(float(v) for v in tgt.split(","))
    assert main(["execute", str(path)]) == 0
    out = capsys.readouterr().out
    assert "verdict: EXECUTES" in out and "task-space error" in out and "tilt_deg max" in out
    assert main(["execute", str(path), "--stance", "r"]) == 2  # no feet: a bad argument
    assert "fixed-base" in capsys.readouterr().err
    traj = tmp_path / "carry_traj.csv"  # the servo targets, played back as they are
    assert main(["execute", str(path), "--export", str(traj)]) == 0
    assert str(traj) in capsys.readouterr().out and traj.with_suffix(".json").is_file()
    assert main(["execute", str(traj)]) == 0
    out = capsys.readouterr().out
    assert "exported trajectory" in out and "verdict: EXECUTES" in out, out


def test_demos_check_of_an_arm_file_judges_every_transition(capsys):
    from robots.experiments.cli import main

    assert main(["demos", "check", "wipe"]) == 0
    out = capsys.readouterr().out
    assert "robot arm" in out and out.count("all valid") == 3 and "height_mm" in out


def test_table_has_violation_rows_only_for_tasks_with_a_known_constraint():
    """The report's violation rows: largest and mean along paths, the demonstrations' own in the
    label, the ratio to them and the executed motion's; none for the humanoid's tasks."""
    from robots.experiments.report import table_markdown, trials_csv

    def rec(task, planner, vmax, vmean, ex, trial=0):
        return {"task": task, "planner": planner, "trial": trial, "success": True,
                "path_length": 3, "n_samples": 10, "tree_size": 5, "n_invalid": 1,
                "smoothness": 0.01, "planning_time_s": 0.5, "executable": True,
                "task_error_mm": 0.2, "violation": {"tilt_deg": {"max": vmax, "mean": vmean}},
                "exec_violation": {"tilt_deg": {"max": ex, "mean": ex / 2}}}  # fmt: skip

    records = [rec("carry", "cRRT", 30.0, 10.0, 25.0), rec("carry", "mRRT", 0.06, 0.01, 0.05),
               rec("carry", "mRRT", 0.03, 0.02, 0.04, 1)]  # fmt: skip
    setups = {"carry": {"demo_violation": {"tilt_deg": {"max": 0.005, "mean": 0.002}}}}
    table = table_markdown(records, ("carry",), ("cRRT", "mRRT"), setups)
    rows = {r.split(" | ")[0][2:]: r.split(" | ")[1:] for r in table.splitlines()}
    assert rows["Largest tilt [deg] along paths (demonstrations: carry 0.005)"] == ["30", "0.06 |"]
    assert rows["Mean tilt [deg] along paths (demonstrations: carry 0.002)"] == ["10", "0.015 |"]
    assert rows["Largest tilt [deg] / the demonstrations' largest"] == ["6e+03", "12 |"]
    assert rows["Largest tilt [deg] along executed motions"] == ["25", "0.05 |"]
    for r in records:
        r["invalid_reasons"] = {}
    header = trials_csv(records).splitlines()[0].split(",")
    assert {"violation_tilt_deg_max", "exec_violation_tilt_deg_mean"} <= set(header)
    for r in records:
        del r["violation"], r["exec_violation"]
    assert "tilt" not in table_markdown(records, ("carry",), ("cRRT", "mRRT"), setups)
