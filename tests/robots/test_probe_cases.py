"""The bad-input and fault cases of the 256-case probe that once ended in a traceback, a hang, a
runaway allocation or a silent non-answer: each now gets one line and exit 2 before any work
(or, for a planner that makes no progress, a record that says why)."""

import csv

import numpy as np
import pytest

from robots.demonstrations import load_demonstrations, save
from robots.demonstrations.data import Demonstrations
from robots.experiments.cli import main
from robots.runner import Job, RecordsMismatchError
from robots.sim import ExecutionConfig, save_trajectory, time_path


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


def _no_work(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("work started before the input was checked")

    monkeypatch.setattr("robots.experiments.trial.prepare_task", fail)
    monkeypatch.setattr("robots.experiments.table1.prepare", fail)


def test_a_billion_trials_are_refused_before_any_job_is_built(tmp_path, capsys, monkeypatch):
    _no_work(monkeypatch)
    assert main(["table1", "--trials", "1000000000", "--out", str(tmp_path / "o")]) == 2
    line = _one_line(capsys)
    assert "6,000,000,000 jobs; one run takes at most 100,000" in line, line
    assert not (tmp_path / "o").exists()


def test_a_million_grid_points_are_refused_without_listing_them(tmp_path, capsys):
    axes = ["step_scale", "goal_bias", "tolerance_steps", "max_tilt_deg", "max_gyro", "max_speed"]
    grid = "\n".join(f"{a} = [{', '.join(str(0.01 * (i + 1)) for i in range(10))}]" for a in axes)
    f = tmp_path / "big.toml"
    f.write_text(f'tasks = ["step"]\n[grid]\n{grid}\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    line = _one_line(capsys)
    assert "10 x 10 x 10 x 10 x 10 x 10 = 1,000,000 points; at most 10,000" in line, line


def test_a_grid_within_the_point_limit_but_over_the_job_limit_is_refused(tmp_path, capsys):
    values = ",".join(str(0.01 * (i + 1)) for i in range(100))
    argv = ["sweep", "--tasks", "step", "kick", "--grid", f"goal_bias={values}"]
    assert main([*argv, "--grid", f"step_scale={values}", "--trials", "10"]) == 2
    assert "2 tasks x 10000 grid points x 2 planners x 10 trials" in _one_line(capsys)


def test_yaml_aliases_are_refused_at_once(tmp_path, capsys):
    pytest.importorskip("yaml")
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        prev, cur = chr(ord("a") + i - 1), chr(ord("a") + i)
        lines.append(f"{cur}: &{cur} [{', '.join(f'*{prev}' for _ in range(9))}]")
    f = tmp_path / "laughs.yaml"
    f.write_text("\n".join(lines) + "\n")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "anchors and aliases" in _one_line(capsys)


def test_a_huge_grid_file_is_refused_by_its_size(tmp_path, capsys):
    f = tmp_path / "huge.toml"
    f.write_text("# " + "x" * (2 << 20) + "\n")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "bytes; a grid file has at most" in _one_line(capsys)


def test_a_toml_syntax_error_says_where(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('tasks = ["step"]\ntrials = \n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "(at line 2, column" in _one_line(capsys)


def test_a_cache_that_is_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "cache"
    f.write_text("not a folder")
    assert main(["sweep", "--tasks", "step", "--cache", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "is an existing file; expected a folder" in _one_line(capsys)


@pytest.mark.parametrize("value", ["inf", "-inf", "nan"])
def test_a_target_yaw_that_is_not_finite_is_refused(capsys, value):
    argv = ["plan", "--demos", "step", "--target", "0.04,0.09,0", f"--target-yaw={value}"]
    assert main(argv) == 2
    assert f"expected a finite number; got '{value}'" in _one_line(capsys)


@pytest.fixture(scope="module")
def exported(robot, tmp_path_factory):
    """A valid exported trajectory of the shipped step's first 20 samples."""
    d = tmp_path_factory.mktemp("traj")
    q = load_demonstrations("step").original[:20]
    c, _ = save_trajectory(time_path(robot, q, ExecutionConfig()), d / "traj.csv")
    return c


@pytest.mark.parametrize(
    "csv_text, message",
    [
        ("", "0 data rows"),
        ("time,segment\n", "0 data rows"),
        ("time,segment\n1,2\n3,4\n", "header or row count differs"),
        ("time,segment\n1,2\n3,x\n", "not a table of numbers"),
        ("time,segment\n1,2\n3\n", "not a table of numbers"),
    ],
    ids=["empty", "header only", "other header", "not a number", "short row"],
)
def test_a_damaged_exported_trajectory_is_refused_in_one_line(
    exported, tmp_path, capsys, csv_text, message
):
    c = tmp_path / "traj.csv"
    c.write_text(csv_text)
    (tmp_path / "traj.json").write_bytes(exported.with_suffix(".json").read_bytes())
    assert main(["execute", str(c)]) == 2
    assert message in _one_line(capsys)


def test_a_trajectory_faster_than_the_servos_executes_with_a_warning(exported, tmp_path, capsys):
    with exported.open(newline="") as f:
        rows = list(csv.reader(f))
    col = rows[0].index("l_knee")
    rows[10][col] = repr(float(rows[10][col]) + 0.8)  # 0.8 rad in one 5 ms step
    c = tmp_path / "jump.csv"
    with c.open("w", newline="") as f:
        csv.writer(f).writerows(rows)
    (tmp_path / "jump.json").write_bytes(exported.with_suffix(".json").read_bytes())
    main(["execute", str(c)])
    err = capsys.readouterr().err
    assert "warning:" in err and "row 10 moves l_knee's target by 0.8" in err, err
    main(["execute", str(exported)])  # the exported one itself: no warning
    assert "warning" not in capsys.readouterr().err


def test_a_csv_with_a_byte_order_mark_imports(tmp_path):
    demos = load_demonstrations("step")
    p = tmp_path / "bom.csv"
    with p.open("w", newline="", encoding="utf-8-sig") as f:  # as spreadsheet programs write
        w = csv.writer(f)
        w.writerow(["time", *demos.joint_names])
        for k, row in enumerate(demos.original):
            w.writerow([k * demos.dt, *row])
    out = tmp_path / "bom.json"
    assert main(["demos", "import", str(p), "-o", str(out)]) == 0
    assert np.abs(load_demonstrations(out).original - demos.original).max() < 1e-12


@pytest.fixture(scope="module")
def beyond_limits(robot, tmp_path_factory):
    """The shipped step with one sample of l_knee 0.5 rad past its upper limit."""
    demos = load_demonstrations("step")
    trajs = [t.copy() for t in demos.trajectories]
    j = list(demos.joint_names).index("l_knee")
    trajs[1][7, j] = robot.planning_upper[j] + 0.5
    bad = Demonstrations("bad_step", demos.joint_names, demos.dt, trajs, dict(demos.metadata))
    return save(bad, tmp_path_factory.mktemp("lim") / "bad_step.json")


@pytest.mark.parametrize("command", ["fit", "plan"])
def test_demonstrations_outside_the_joint_limits_are_refused_before_training(
    beyond_limits, tmp_path, capsys, monkeypatch, command
):
    _no_work(monkeypatch)
    monkeypatch.setattr("torchmanifold.fit_lsml", lambda *a, **k: pytest.fail("trained"))
    argv = ["fit", str(beyond_limits), "-o", str(tmp_path / "m.safetensors")]
    if command == "plan":
        argv = ["plan", "--demos", str(beyond_limits), "--cache", str(tmp_path / "c")]
    assert main(argv) == 2
    line = _one_line(capsys)
    assert "perturbed 1 trajectory, sample[7]" in line and "l_knee" in line, line


def test_a_table1_task_outside_the_joint_limits_is_refused(beyond_limits, robot, tmp_path):
    from robots.exceptions import RobotError
    from robots.experiments import prepare_task

    with pytest.raises(RobotError, match="l_knee"):
        prepare_task(beyond_limits, tmp_path / "cache", robot=robot)
    assert not (tmp_path / "cache").exists()  # nothing trained


def test_a_demonstration_file_too_large_to_train_names_a_stride(tmp_path, capsys, monkeypatch):
    demos = load_demonstrations("step")
    dense = [np.repeat(t, 60, axis=0) for t in demos.trajectories]  # > 20,000 points
    n = sum(len(t) for t in dense)
    dense_demos = Demonstrations("dense", demos.joint_names, demos.dt / 60, dense, {})
    f = save(dense_demos, tmp_path / "d.json")
    monkeypatch.setattr("torchmanifold.fit_lsml", lambda *a, **k: pytest.fail("trained"))
    assert main(["fit", str(f), "-o", str(tmp_path / "m.safetensors")]) == 2
    line = _one_line(capsys)
    assert f"{n:,} points" in line and "--stride 2" in line, line


def test_fit_lsml_refuses_more_points_than_it_can_train_before_any_work():
    import torch

    from torchmanifold import InvalidArgumentError, fit_lsml
    from torchmanifold.fit import MAX_TRAINING_POINTS

    x = torch.zeros(MAX_TRAINING_POINTS + 1, 3, dtype=torch.float64)
    with pytest.raises(InvalidArgumentError, match="N=20,001 points; training takes at most"):
        fit_lsml(x)


def test_a_resume_with_other_arguments_names_the_command_to_type(tmp_path):
    from robots.experiments.cli_common import error_text
    from robots.runner import RecordsFile

    path = tmp_path / "records.jsonl"
    RecordsFile.open(path, sweep="run-A", jobs=[Job("a", {"x": 1})], resume=False).close()
    with pytest.raises(RecordsMismatchError) as e:
        RecordsFile.open(path, sweep="run-B", jobs=[Job("a", {"x": 2})], resume=True)
    text = error_text(e.value)
    assert "--resume" in text and "resume=False" not in text
    assert "resume=False" in str(e.value)  # the library keeps its API's advice


@pytest.mark.parametrize("other", [Job("b", {"x": 1}), Job("a", {"x": 2})], ids=["id", "params"])
def test_a_resume_whose_records_name_other_jobs_names_the_command_too(tmp_path, other):
    from robots.experiments.cli_common import error_text
    from robots.runner import JobRecord, RecordsFile

    path = tmp_path / "records.jsonl"
    job = Job("a", {"x": 1})
    with RecordsFile.open(path, sweep="s", jobs=[job], resume=False) as store:
        store.append(JobRecord(job.id, job.params_hash, "ok", 1, record={"y": 1}))
    with pytest.raises(RecordsMismatchError) as e:
        RecordsFile.open(path, sweep="s", jobs=[other], resume=True)
    assert e.value.other_run and "--resume" in error_text(e.value)


def test_a_lock_file_that_loops_is_one_line_on_resume(tmp_path, capsys, monkeypatch):
    _no_work(monkeypatch)
    work = tmp_path / ".o.work"
    work.mkdir()
    (work / "lock").symlink_to(work / "lock")
    argv = ["table1", "--quick", "--tasks", "step", "--out", str(tmp_path / "o"), "--resume"]
    assert main(argv) == 2
    assert "lock file" in _one_line(capsys)
