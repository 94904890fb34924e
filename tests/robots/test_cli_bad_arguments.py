"""The command line's promise for a bad argument, for every subcommand: exit status 2, one line
on stderr naming the problem, no traceback, nothing written, and no torch, MuJoCo or Numba
loaded (so it answers at once; bench_cli.py times it). Each case runs in a fresh process whose
working folder starts empty and must stay empty."""

import subprocess
import sys

import pytest

from robots.experiments.cli import DEMOS_COMMANDS, SUBCOMMANDS

HEAVY = ("torch", "mujoco", "numba")
DRIVER = (
    "import atexit, runpy, sys\n"
    f"heavy = {HEAVY!r}\n"
    "atexit.register(lambda: print('loaded:', *sorted(m for m in heavy if m in sys.modules)))\n"
    "sys.argv = ['mrrt', *sys.argv[1:]]\n"
    "runpy.run_module('robots.experiments', run_name='__main__')\n"
)

# (argv, a fragment of the one error line); "{new}" is a path that must not appear afterwards
CASES = [
    (["nosuchcommand"], "invalid choice: 'nosuchcommand'"),
    (["table1", "--trials", "0", "--out", "{new}"], "--trials: expected an integer >= 1"),
    (["table1", "--seed", "-1"], "a seed must be in"),
    (["table1", "--tasks", "nosuch"], "unknown task 'nosuch'"),
    (["table1", "--workers", "x"], "--workers: expected an integer >= 1"),
    (["table1", "--backend", "slurm"], "invalid choice: 'slurm'"),
    (["table1", "--out", "{user}"], "not a result set"),
    (["table1", "--planners", "mrrt-state", "--tasks", "carry", "--out", "{new}"],
     "planner 'mRRT-state' plans in phase space on a stateful physics evaluator, but task "
     "'carry': robot 'arm' has none"),
    (["goals", "--trials", "-3"], "--trials: expected an integer >= 1"),
    (["goals", "--tasks", "walk"], "invalid choice: 'walk'"),
    (["goals", "--holdout", "kick"], "expected TASK=V1,V2,..."),
    (["goals", "--out", "{user}"], "not a result set"),
    (["sweep", "--grid", "stepsize=1", "--out", "{new}"], "unknown setting 'stepsize'"),
    (["sweep", "--grid", "goal_bias=2"], "goal_bias='2': expected a number in [0, 1]"),
    (["sweep", "--trials", "0"], "--trials: expected an integer >= 1"),
    (["sweep", "--out", "{user}"], "not a result set"),
    (["fit", "no-such-demos.json", "-o", "{new}/m.safetensors"], "no-such-demos.json"),
    (["fit", "step", "-o", "{user}"], "is a folder"),
    (["fit", "step", "-o", "m.safetensors", "--n-iter", "0"], "--n-iter: expected an integer"),
    (["fit", "step", "-o", "m.safetensors", "--stride", "0"], "--stride: expected an integer"),
    (["plan", "--planner", "rrt*"], "unknown planner 'rrt*'"),
    (["plan", "--demos", "step", "--goal-bias", "2"], "expected a number in [0, 1]"),
    (["plan", "--demos", "step", "--target", "0,0,x"], "'x' in '0,0,x' is not a number"),
    (["plan", "--demos", "step", "--target-yaw", "nan"], "expected a finite number"),
    (["plan", "--demos", "step", "--cache", "{file}"], "is an existing file"),
    (["plan", "--demos", "step", "--target", "1,2"], "--target needs x,y,z [m]; got 2"),
    (["plan", "--demos", "step", "--target-yaw", "0.1"], "--target-yaw needs --target"),
    (["plan", "--goal", "0,0"], "give --model MODEL.safetensors or --demos"),
    (["execute", "{file}", "--anyway", "--index", "x"], "--index"),
    (["execute", "no-such-path.json"], "is not a file"),
    (["execute", "{file}", "--speed-fraction", "0"], "expected a finite number > 0"),
    (["execute", "{file}", "--gif", "{user}"], "is a folder"),
    (["demos", "generate", "--only", "nosuch"], "invalid choice: 'nosuch'"),
    (["demos", "record", "no-such-spec.toml"], "no-such-spec.toml"),
    (["demos", "check", "no-such.json"], "'no-such.json' is not a file"),
    (["demos", "check", "nosuch"], "neither a file nor a shipped set"),
    (["demos", "plot", "step", "-o", "{user}"], "is a folder"),
    (["demos", "import", "no-such.csv", "-o", "{new}.json"], "is not a file"),
    (["demos", "import", "{file}", "-o", "x.json", "--dt", "-1"], "expected a finite number > 0"),
    (["view", "--port", "70000"], "70000"),
]


def test_every_subcommand_has_a_case():
    covered = {argv[0] for argv, _ in CASES}
    assert set(SUBCOMMANDS) <= covered, set(SUBCOMMANDS) - covered
    demos = {argv[1] for argv, _ in CASES if argv[0] == "demos"}
    assert set(DEMOS_COMMANDS) <= demos, set(DEMOS_COMMANDS) - demos


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_a_bad_argument_is_one_line_exit_2_and_writes_nothing(tmp_path, argv, message):
    cwd, other = tmp_path / "cwd", tmp_path / "other"
    cwd.mkdir()
    (other / "user").mkdir(parents=True)
    (other / "user" / "notes.txt").write_text("mine")
    (other / "file.txt").write_text("a file")
    fill = {"new": str(other / "new"), "user": str(other / "user"), "file": str(other / "file.txt")}
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    out = subprocess.run(
        [sys.executable, "-c", DRIVER, *(a.format(**fill) for a in argv)],
        capture_output=True,
        text=True,
        timeout=60,  # a hang fails here; the time itself is bench_cli.py's
        cwd=cwd,
    )
    err = out.stderr.strip().splitlines()
    assert out.returncode == 2, out.stderr[-2000:]
    assert len(err) == 1 and err[0].startswith("mrrt"), err
    assert message in err[0], err[0]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    loaded = [line for line in out.stdout.splitlines() if line.startswith("loaded:")]
    assert loaded == ["loaded:"], loaded  # none of torch, MuJoCo, Numba


def test_an_export_onto_its_input_is_refused_before_the_input_is_read(tmp_path, capsys):
    from robots.experiments.cli import main

    path = tmp_path / "path.csv"  # not even a path file: the check comes first
    path.write_text("mine")
    assert main(["execute", str(path), "--export", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "would overwrite the input" in err[0], err
    assert path.read_text() == "mine" and sorted(tmp_path.iterdir()) == [path]
