"""The `mrrt` command line: a user's own demonstrations through import, check, fit, plan, execute
and a 1-trial Table 1 by file path; every subcommand's --help; bad arguments exit 2 at once."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robots.demonstrations import load_demonstrations
from robots.experiments.cli import DEMOS_COMMANDS, SUBCOMMANDS, main, table1_main
from robots.path_file import read_path

ROOT = Path(__file__).parents[2]
FAST_FIT = ["--n-iter", "10", "--n-restarts", "1", "--n-centres", "20"]


def _env():
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", MUJOCO_GL="egl")
    return env


def _cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "robots.experiments", *argv],
        capture_output=True,
        text=True,
        env=_env(),
        cwd=ROOT,
        timeout=600,
    )


@pytest.fixture(scope="module")
def user_files(tmp_path_factory):
    """CSVs of a user's own step (the shipped one at half the rate, nudged), imported and fitted
    through the CLI; returns the folder."""
    d = tmp_path_factory.mktemp("user")
    demos = load_demonstrations("step")
    names = list(demos.joint_names)
    files = []
    for i, traj in enumerate(demos.trajectories):
        q = traj[::2].copy()
        q[1:-1] += 1e-4 * (i + 1)  # not the shipped samples
        p = d / f"angles_{i}.csv"
        with p.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time", *reversed(names)])  # any column order
            for k, row in enumerate(q):
                w.writerow([f"{k * 2 * demos.dt:.6f}", *(repr(float(v)) for v in row[::-1])])
        files.append(str(p))
    assert main(["demos", "import", *files, "-o", str(d / "mine.json"), "--task", "mine"]) == 0
    # fit through the CLI in a subprocess
    r = _cli("fit", str(d / "mine.json"), "-o", str(d / "mine.safetensors"), *FAST_FIT)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "step size" in r.stdout and "Traceback" not in r.stderr
    return d


def test_import_gives_the_user_file(user_files):
    demos = load_demonstrations(user_files / "mine.json")
    ref = load_demonstrations("step")
    assert demos.task == "mine" and demos.dt == pytest.approx(2 * ref.dt)
    assert len(demos.trajectories) == 3
    diff = np.abs(demos.original - ref.original[::2]).max()
    assert 0 < diff < 1e-3, diff


def test_fit_writes_a_model_with_its_metadata(user_files):
    import torchmanifold

    meta = torchmanifold.read_metadata(user_files / "mine.safetensors")["extra"]
    assert meta["demonstrations"] == str((user_files / "mine.json").resolve())
    assert meta["step_size"] > 0 and len(meta["lower"]) == len(meta["upper"]) == 10
    assert all(lo < hi for lo, hi in zip(meta["lower"], meta["upper"], strict=True))
    assert meta["lsml"]["n_iter"] == 10


def test_plan_and_execute_by_file_path(user_files, tmp_path, capsys):
    model, path = user_files / "mine.safetensors", tmp_path / "path.json"
    argv = ["plan", "--model", str(model), "--max-iterations", "400", "--seed", "1"]
    assert main([*argv, "-o", str(path), "--csv", str(tmp_path / "path.csv")]) == 0
    out = capsys.readouterr().out
    assert "mRRT on 'mine': success" in out and "n_samples" in out
    doc = json.loads(path.read_text())
    q = np.array(doc["path"])
    assert doc["format"] == "manifold-rrt.path" and q.shape[1] == 10 and len(q) >= 2
    assert np.allclose(q[0], load_demonstrations(user_files / "mine.json").start)
    planned = read_path(path, joint_names=doc["joint_names"])  # the library reads it too
    assert np.array_equal(planned.vertices, q) and planned.success and planned.planner == "mRRT"
    assert planned.metrics == doc["metrics"] and planned.to_json() == doc
    with (tmp_path / "path.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == doc["joint_names"] and np.allclose(np.array(rows[1:], float), q)

    traj = tmp_path / "traj.csv"
    assert main(["execute", str(path), "--export", str(traj)]) == 0
    out = capsys.readouterr().out
    assert "verdict: EXECUTES" in out and "end support: double" in out
    # the exported trajectory reloads and replays to the same verdict
    assert main(["execute", str(traj)]) == 0
    assert "verdict: EXECUTES" in capsys.readouterr().out
    # the path CSV executes too
    assert main(["execute", str(tmp_path / "path.csv")]) == 0


def test_plan_to_a_task_space_target_with_crrt(user_files, tmp_path, capsys):
    path = tmp_path / "p.json"
    argv = ["plan", "--model", str(user_files / "mine.safetensors"), "--planner", "crrt"]
    assert main([*argv, "--target", "0.04,0.09,0", "--max-iterations", "400", "-o", str(path)]) in (
        0,
        1,
    )
    out = capsys.readouterr().out
    assert "task-space goal [0.04, 0.09, 0.0] m: ok" in out, out
    if "planning failed" in out:  # a failed plan is recorded as failed
        assert json.loads(path.read_text())["success"] is False
    else:
        doc = json.loads(path.read_text())
        assert doc["target"] == [0.04, 0.09, 0.0] and doc["end"] == "connected"
        gap = np.abs(np.array(doc["path"][-1]) - np.array(doc["goal"])).max()
        assert gap <= 1e-9, gap  # end to end, cRRT: the path ends on the solved goal
    # a target that the manifold cannot reach: the solver's message, exit 1, no path
    assert main([*argv, "--target", "0.5,0,0", "-o", str(tmp_path / "far.json")]) == 1
    assert "unreachable: best error" in capsys.readouterr().out
    assert not (tmp_path / "far.json").exists()


def test_a_path_with_a_bad_segment_fails_to_execute(user_files, tmp_path, capsys, robot):
    doc = json.loads((user_files / "mine.json").read_text())
    q = np.array(doc["trajectories"][0]["samples"])
    mid = len(q) // 2
    leap = q[mid].copy()
    leap[6] = 0.95 * robot.planning_upper[6]  # the stance hip swung forward: the robot falls
    bad = np.concatenate([q[: mid + 1], leap[None], q[mid:]])  # segment mid goes to the leap
    path = tmp_path / "bad.json"
    names = doc["joint_names"]
    path.write_text(json.dumps({"format": "manifold-rrt.path", "format_version": 1,
                                "joint_names": names, "path": bad.tolist()}))  # fmt: skip
    assert main(["execute", str(path)]) == 1
    out = capsys.readouterr().out
    assert "verdict: FAILS" in out and "first failing segment" in out
    seg = int(out.split("first failing segment: ")[1].split()[0])
    assert seg in (mid, mid + 1), (seg, mid)  # the leap, or the way back from it


def test_a_failed_plan_is_never_executed_as_a_motion(user_files, tmp_path, capsys):
    """One iteration cannot reach the goal: exit 1, the path file recorded as failed (an
    earlier run's path at the same names replaced, so it cannot pass for this run's), no path
    CSV. Such a file is refused in one line, and played only with --anyway, which says so and
    still exits 1."""
    model, path, csv_path = user_files / "mine.safetensors", tmp_path / "p.json", tmp_path / "p.csv"
    ok = ["plan", "--model", str(model), "--max-iterations", "400", "--seed", "1"]
    assert main([*ok, "-o", str(path), "--csv", str(csv_path)]) == 0  # an earlier success
    doc = json.loads(path.read_text())
    assert doc["end"] == "connected" and doc["success"] is True
    gap = np.abs(np.array(doc["path"][-1]) - np.array(doc["goal"])).max()
    assert gap <= 1e-9, gap  # end to end, mRRT: the path ends on the goal
    argv = ["plan", "--model", str(model), "--max-iterations", "1", "--planner", "crrt"]
    assert main([*argv, "-o", str(path), "--csv", str(csv_path)]) == 1
    out = capsys.readouterr().out
    assert "planning failed (iteration_limit, not reached)" in out, out
    assert json.loads(path.read_text())["success"] is False and not csv_path.exists()
    mine = tmp_path / "mine.csv"
    mine.write_text("a,b\n1,2\n")  # not a path CSV: a failed plan leaves it alone
    assert main([*argv, "--csv", str(mine)]) == 1
    assert mine.read_text() == "a,b\n1,2\n"
    capsys.readouterr()
    assert main(["execute", str(path)]) == 1
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "planning failed (iteration_limit)" in out, out
    assert "verdict" not in out
    assert main(["execute", str(path), "--anyway"]) == 1
    out = capsys.readouterr().out
    assert "PLANNING FAILED (iteration_limit)" in out and "verdict:" in out, out
    assert "but planning failed" in out
    r = _cli("execute", str(path))  # the real command line: exit 1, one line
    assert r.returncode == 1 and r.stdout.count("\n") == 1, (r.stdout, r.stderr[-500:])


def test_demos_record_from_keyframes(tmp_path, capsys):
    """A new task from a keyframe file (JSON here; the shipped example is TOML): recorded,
    checked, its end support kept and checked by mrrt demos check."""
    spec = {
        "name": "shuffle", "duration": 0.62, "end_support": "double",
        "perturbations": {"n": 1, "sigma": 0.002, "seed": 3},
        "keyframes": [
            {"time": 0.0, "left": [0, 0, 0], "right": [0, 0, 0]},
            {"time": 0.16, "left": [0, 0.043, 0.012], "right": [0, 0.043, 0.012]},
            {"time": 0.26, "left": [0, 0.043, 0.042], "right": [0, 0.043, 0.012]},
            {"time": 0.38, "left": [0.02, 0.043, 0.042], "right": [0, 0.043, 0.012]},
            {"time": 0.47, "left": [0.02, 0.043, 0.012], "right": [0, 0.043, 0.012]},
            {"time": 0.60, "left": [0.01, 0, 0.012], "right": [-0.01, 0, 0.012]},
        ],
    }  # fmt: skip
    (tmp_path / "shuffle.json").write_text(json.dumps(spec))
    out = tmp_path / "demos.json"
    assert main(["demos", "record", str(tmp_path / "shuffle.json"), "-o", str(out)]) == 0
    demos = load_demonstrations(out)
    assert demos.task == "shuffle" and len(demos.trajectories) == 2
    assert demos.metadata["end_support"] == "double" and demos.metadata["seed"] == 3
    capsys.readouterr()
    assert main(["demos", "check", str(out)]) == 0
    text = capsys.readouterr().out
    assert "end support: double (from the file's metadata)" in text
    assert text.count("ends in double support") == 2


def test_shipped_keyframe_example_reads(robot):
    from robots.demonstrations.spec import load_spec

    spec = load_spec(ROOT / "robots/data/specs/sidestep.toml", robot.planning_joints)
    assert spec.motion.name == "sidestep" and spec.motion.end_support == "double"
    assert len(spec.motion.keyframes) == 6 and spec.n_perturbed == 2


def test_bad_keyframe_files_exit_2(tmp_path, capsys):
    bad = {
        "no end support": {"name": "x", "duration": 0.5, "keyframes": []},
        "moving start": {"name": "x", "duration": 0.5, "end_support": "double", "keyframes": [
            {"time": 0.0, "left": [0.01, 0, 0], "right": [0, 0, 0]},
            {"time": 0.2, "left": [0, 0, 0], "right": [0, 0, 0]}]},
        "bad support": {"name": "x", "duration": 0.5, "end_support": "hop", "keyframes": []},
    }  # fmt: skip
    want = ("missing 'end_support'", "keyframes[0] must be the standing pose", "end_support")
    for (label, doc), msg in zip(bad.items(), want, strict=True):
        f = tmp_path / f"{label.replace(' ', '_')}.json"
        f.write_text(json.dumps(doc))
        assert main(["demos", "record", str(f), "-o", str(tmp_path / "o.json")]) == 2, label
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, (label, err)
        assert not (tmp_path / "o.json").exists()


def test_demos_import_keeps_an_end_support(user_files, tmp_path, capsys):
    files = sorted(str(p) for p in user_files.glob("angles_*.csv"))
    out = tmp_path / "mine2.json"
    assert main(["demos", "import", *files, "-o", str(out), "--end-support", "double"]) == 0
    assert load_demonstrations(out).metadata["end_support"] == "double"
    capsys.readouterr()
    assert main(["demos", "check", str(user_files / "mine.json")]) == 0
    assert "the file names no end support" in capsys.readouterr().out


def test_demos_check_and_plot(user_files, tmp_path, capsys):
    assert main(["demos", "check", str(user_files / "mine.json")]) == 0
    out = capsys.readouterr().out
    assert out.count("all valid") == 3 and "check passed" in out
    png = tmp_path / "mine.png"
    assert main(["demos", "plot", str(user_files / "mine.json"), "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_table1_one_trial_by_file_path(user_files, tmp_path, capsys):
    out = tmp_path / "t1"
    argv = ["--tasks", str(user_files / "mine.json"), "--trials", "1", "--max-iterations", "200"]
    argv += ["--workers", "1", "--no-render", "--out", str(out)]
    assert main(["table1", *argv]) == 0
    text = capsys.readouterr().out
    assert "mine" in text
    with (out / "trials.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and {r["planner"] for r in rows} == {"cRRT", "mRRT"}
    assert {r["task"] for r in rows} == {"mine"}
    assert (out / "table1.md").is_file()
    # mrrt plan --demos uses the model that the table trained (the experiment's cache)
    argv = ["plan", "--demos", str(user_files / "mine.json"), "--cache", str(tmp_path / "models")]
    assert main([*argv, "--planner", "crrt", "--max-iterations", "200"]) in (0, 1)
    assert "(cached)" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv",
    [[c, "--help"] for c in SUBCOMMANDS]
    + [["demos", c, "--help"] for c in DEMOS_COMMANDS]
    + [["--help"]],  # fmt: skip
    ids=lambda a: " ".join(a[:-1]) or "mrrt",
)
def test_every_subcommand_has_help(argv, capsys):
    """goals and sweep live in their own modules (robots.experiments.goals, .sweep): on a
    branch without them these two cases fail, with a one-line error and exit 2."""
    assert main(argv) == 0, capsys.readouterr().err
    assert "usage: mrrt" in capsys.readouterr().out


def test_table1_help_lists_walk_without_paper_values(capsys):
    assert main(["table1", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "walk without" in out


def test_mrrt_table1_is_an_alias(capsys):
    assert table1_main(["--help"]) == 0
    assert "usage: mrrt table1" in capsys.readouterr().out
    assert table1_main(["--trials", "0"]) == 2


def _bad_cases(d: Path) -> list[list[str]]:
    demos, model = str(d / "mine.json"), str(d / "mine.safetensors")
    folder, afile = str(d), str(d / "mine.json")
    ten = ",".join(["0"] * 10)
    nan_goal = ",".join(["0"] * 9 + ["nan"])
    return [
        ["table1", "--tasks", "nosuchtask"],
        ["table1", "--tasks", folder],
        ["table1", "--tasks", demos, demos],
        ["table1", "--tasks", str(d / "damaged.json")],
        ["table1", "--trials", "0"],
        ["table1", "--seed", "-1"],
        ["table1", "--seed", "2**64"],
        ["table1", "--workers", "0"],
        ["table1", "--max-iterations", "x"],
        ["table1", "--out", afile],
        ["table1", "--address", "auto"],
        ["table1", "--backend", "spark"],
        ["fit", str(d / "missing.json"), "-o", str(d / "new.safetensors")],
        ["fit", folder, "-o", str(d / "new.safetensors")],
        ["fit", str(d / "damaged.json"), "-o", str(d / "new.safetensors")],
        ["fit", demos, "-o", folder],
        ["fit", demos, "-o", str(d / "new.safetensors"), "--manifold-dim", "10"],
        ["fit", demos, "-o", str(d / "new.safetensors"), "--seed", "-3"],
        ["plan"],
        ["plan", "--model", model, "--start", "0,0,0"],
        ["plan", "--model", model, "--goal", nan_goal],
        ["plan", "--model", model, "--goal", ten, "--target", "0.04,0.09,0"],
        ["plan", "--model", model, "--target", "0.04,0.09"],
        ["plan", "--model", model, "--start", "9" + ten[1:]],  # outside the sampling box
        ["plan", "--demos", demos, "--cache", str(d / "cache"), "--goal", "9" + ten[1:]],
        ["plan", "--model", folder],
        ["plan", "--model", demos],  # not a checkpoint
        ["plan", "--demos", str(d / "damaged.json")],
        ["plan", "--model", model, "--planner", "prm"],
        ["plan", "--model", model, "--goal-bias", "1.5"],
        ["plan", "--model", model, "-o", folder],
        ["execute", str(d / "missing.json")],
        ["execute", folder],
        ["execute", demos, "--speed-fraction", "2"],
        ["execute", demos, "--index", "7"],
        ["execute", model],
        ["demos", "import", str(d / "missing.csv"), "-o", str(d / "x.json")],
        ["demos", "import", str(d / "angles_0.csv"), "-o", str(d / "x.json"), "--dt", "0.5"],
        ["demos", "check", "nosuchset"],
        ["demos", "generate", "--only", "dance"],
        ["demos", "frobnicate"],
        ["nosuchcommand"],
    ]


def test_bad_arguments_exit_2_before_any_work(user_files, capsys):
    (user_files / "damaged.json").write_text('{"format": "manifold-rrt.demonstrations", "task"')
    for argv in _bad_cases(user_files):
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2, (argv, code, err)
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, (argv, err)
        assert "error:" in err, (argv, err)
    assert not (user_files / "new.safetensors").exists()  # no training ran
    assert not (user_files / "cache").exists()
    assert not (user_files / "x.json").exists()


def test_bad_arguments_through_the_cli(user_files):
    r = _cli("fit", str(user_files), "-o", str(user_files / "new.safetensors"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "is not a file (a folder)" in r.stderr
    r = _cli("plan", "--model", str(user_files / "mine.safetensors"), "--goal", "1,nan")
    assert r.returncode == 2 and "finite" in r.stderr and "Traceback" not in r.stderr
