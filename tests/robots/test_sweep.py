"""`mrrt sweep`: grids from TOML files and --grid flags (and their errors, before any work), a
tiny sweep's outputs, the same records on Ray, and resume after a partial run."""

import argparse
import csv
import json

import pytest

from robots.experiments import sweep as sw
from robots.runner import read_records

TINY = ["--tasks", "step", "--grid", "step_scale=2,2.5", "--grid", "max_iterations=40"]


def parse(argv):
    p = argparse.ArgumentParser()
    sw.add_arguments(p)
    return p.parse_args(argv)


def run(argv) -> int:
    """``mrrt sweep ARGV``'s exit status (argparse's errors included)."""
    try:
        return sw.main(parse(argv))
    except SystemExit as e:
        return e.code


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One model cache for the module: the step manifold is trained once."""
    return tmp_path_factory.mktemp("models")


def write(tmp_path, text, name="grid.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ---- grids --------------------------------------------------------------------------------


def test_a_toml_file_gives_tasks_planners_and_the_grid(tmp_path):
    f = write(
        tmp_path,
        'tasks = ["kick"]\ntrials = 3\nseed = 5\n[grid]\nstep_scale = [0.5, 1]\n'
        "goal_bias = [0.05, 0.1, 0.2]\nmax_tilt_deg = 25\nn_demos = [2, 3]\n",
    )
    spec = sw.spec_from_args(parse([str(f)]))
    assert spec.tasks == ("kick",) and spec.planners == ("cRRT", "mRRT")
    assert (spec.trials, spec.seed) == (3, 5)
    assert spec.grid.names == ("step_scale", "goal_bias", "max_tilt_deg", "n_demos")
    assert spec.grid.swept == ("step_scale", "goal_bias", "n_demos")  # one value: fixed
    points = spec.grid.points()
    assert len(points) == 2 * 3 * 1 * 2
    assert points[0] == {"step_scale": 0.5, "goal_bias": 0.05, "max_tilt_deg": 25.0, "n_demos": 2}
    assert points[-1] == {"step_scale": 1.0, "goal_bias": 0.2, "max_tilt_deg": 25.0, "n_demos": 3}
    assert spec.grid.label(points[1]) == "step_scale=0.5,goal_bias=0.05,max_tilt_deg=25,n_demos=3"
    planner, n_demos, rollout = sw.split_point(points[1])
    assert planner == {"step_scale": 0.5, "goal_bias": 0.05}
    assert (n_demos, rollout) == (3, {"max_tilt_deg": 25.0})


def test_flags_replace_the_files_axes_and_keys(tmp_path):
    f = write(tmp_path, 'tasks = ["kick"]\n[grid]\nstep_scale = [0.5, 1]\ngoal_bias = [0.1]\n')
    args = parse([str(f), "--grid", "goal_bias=0.05,0.2", "--grid", "crrt_norm=1,2", "--tasks",
                  "step", "--planners", "mRRT", "--trials", "2"])  # fmt: skip
    spec = sw.spec_from_args(args)
    assert spec.tasks == ("step",) and spec.planners == ("mRRT",) and spec.trials == 2
    assert spec.grid.to_json() == {
        "step_scale": [0.5, 1.0], "goal_bias": [0.05, 0.2], "crrt_norm": [1, 2]
    }  # fmt: skip
    assert sw.parse_grid_flag("sampling=box,manifold") == ("sampling", ("box", "manifold"))
    assert sw.parse_grid_flag(" max_iterations = 100 ,200") == ("max_iterations", (100, 200))


def test_the_shipped_default_ablation():
    spec = sw.spec_from_args(parse(["default"]))
    assert spec.tasks == ("step", "kick") and spec.trials == 10
    assert spec.grid.to_json() == {"step_scale": [0.5, 1.0, 2.0], "goal_bias": [0.05, 0.1, 0.2]}
    assert sw.SHIPPED_DIR.parent.name == "data"  # robots/data/** is package data
    assert "default" in sw.shipped_grids()


@pytest.mark.parametrize(
    "flag, message",
    [
        ("stepscale=1,2", r"unknown setting 'stepscale'; valid settings: .*goal_bias.*step_scale"),
        ("step_scale=1,-2", r"step_scale='-2': expected a number > 0"),
        ("goal_bias=0.1,1.5", r"goal_bias='1.5': expected a number in \[0, 1\]"),
        ("max_iterations=10.5", r"max_iterations='10.5': expected an integer >= 1"),
        ("crrt_norm=3", r"crrt_norm='3': expected one of \[1, 2\]"),
        ("sampling=grid", r"sampling='grid': expected one of \['box', 'manifold'\]"),
        ("step_scale=1,1.0", r"repeats a value"),
        ("step_scale=nan", r"expected a finite number"),
        ("step_scale", r"expected NAME=V1,V2"),
        ("=1,2", r"expected NAME=V1,V2"),
    ],
)
def test_a_bad_flag_names_the_setting_or_value(flag, message):
    with pytest.raises(argparse.ArgumentTypeError, match=message):
        sw.parse_grid_flag(flag)


def test_a_bad_flag_exits_2_at_parse_time(capsys):
    with pytest.raises(SystemExit) as e:
        parse(["--grid", "goalbias=0.1"])
    assert e.value.code == 2
    assert "valid settings" in capsys.readouterr().err


@pytest.mark.parametrize(
    "text, message",
    [
        ("[grid]\nstepsize = [1]\n", r"unknown setting 'stepsize'; valid settings"),
        ("[grid]\nstep_scale = [1, 0]\n", r"step_scale=0: expected a number > 0"),
        ("[grid]\nstep_scale = []\n", r"no values"),
        ("[grid]\nmax_iterations = [true]\n", r"not a boolean"),
        ("grid = 3\n", r"\[grid\] must be a table"),
        ("task = ['step']\n", r"unknown key\(s\) \['task'\]; valid keys"),
        ("trials = 0\n", r"trials must be an integer >= 1"),
        ("tasks = []\n", r"tasks must be a non-empty list"),
        ("[grid\n", r"cannot read the grid file"),
    ],
)
def test_a_bad_file_is_refused_naming_the_problem(tmp_path, text, message):
    f = write(tmp_path, text)
    with pytest.raises(sw.SweepError, match=message):
        sw.spec_from_args(parse([str(f)]))


def test_a_yaml_file(tmp_path):
    pytest.importorskip("yaml")
    f = write(tmp_path, "tasks: [step]\ngrid:\n  goal_bias: [0.05, 0.1]\n", "g.yaml")
    spec = sw.spec_from_args(parse([str(f)]))
    assert spec.grid.to_json() == {"goal_bias": [0.05, 0.1]}


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--grid", "n_demos=2,4"], "n_demos=4: task 'step' has only 3 demonstrations"),
        (["--planners", "cRRT", "xRRT"], "unknown planner 'xRRT'"),
        (["--tasks", "stepp"], "task 'stepp'"),
        (["--grid", "max_speed=1e400"], "max_speed='1e400': expected a finite number"),
        (["--grid", "max_airborne_steps=0"], "expected an integer >= 1"),
        (["missing.toml"], "grid file 'missing.toml' not found"),
    ],
)
def test_bad_input_exits_2_before_any_work(tmp_path, monkeypatch, capsys, argv, message):
    def no_work(*a, **k):
        raise AssertionError("work started before the input was checked")

    monkeypatch.setattr("robots.experiments.trial.prepare_task", no_work)
    monkeypatch.setattr("robots.runner.ResultSet", no_work)
    out = tmp_path / "out"
    args = [*argv, "--tasks", "step"] if argv[0] != "--tasks" else argv
    assert run([*args, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


# ---- sweeps ------------------------------------------------------------------------------


def _comparable(out):
    _, recs, _ = read_records(out / "records.jsonl")
    return sorted((r.comparable() for r in recs), key=lambda r: r["job_id"])


def assert_same_records(a, b):
    """Records equal, timings aside; ``smoothness`` to 1e-12 relative: it comes from
    ``torch.linalg.lstsq``, whose MKL rounding varies in the last bits from call to call on the
    same input (memory alignment), even in one process. Everything else is bit-identical."""
    assert [r["job_id"] for r in a] == [r["job_id"] for r in b]
    for x, y in zip(a, b, strict=True):
        x, y = json.loads(json.dumps(x)), json.loads(json.dumps(y))
        sx, sy = x["record"].pop("smoothness"), y["record"].pop("smoothness")
        assert sx == pytest.approx(sy, rel=1e-12, abs=1e-15), (x["job_id"], sx - sy)
        assert x == y


def test_a_tiny_sweep_writes_records_points_report_and_plots(tmp_path, cache):
    out = tmp_path / "sweep"
    assert run([*TINY, "--trials", "1", "--workers", "1", "--cache", str(cache),
                "--out", str(out)]) == 0  # fmt: skip
    files = json.loads((out / "result_set.json").read_text())["files"]
    assert set(files) >= {"points.csv", "records.jsonl", "ratios_step_scale.png", "sweep.json"}
    assert (out / "ratios_step_scale.png").read_bytes()[:4] == b"\x89PNG"
    assert not (out / "ratios_max_iterations.png").exists()  # a fixed setting: no plot
    _, recs, _ = read_records(out / "records.jsonl")
    ids = [r.job_id for r in recs]
    assert sorted(ids) == sorted(
        f"step/step_scale={s},max_iterations=40/{p}/trial-000"
        for s in ("2", "2.5") for p in ("cRRT", "mRRT")
    )  # fmt: skip
    for r in recs:
        assert r.ok, r.error
        assert r.record["settings"]["max_iterations"] == 40
        assert r.record["settings"]["step_scale"] == float(r.job_id.split("=")[1].split(",")[0])
    rows = list(csv.DictReader((out / "points.csv").open()))
    assert len(rows) == 4
    by = {(r["step_scale"], r["planner"]): r for r in rows}
    rec = {(r.record["settings"]["step_scale"], r.record["planner"]): r.record for r in recs}
    for (s, p), row in by.items():
        assert float(row["n_samples"]) == rec[float(s), p]["n_samples"]
        assert float(row["n_invalid"]) == rec[float(s), p]["n_invalid"]
        assert int(row["trials"]) == 1
    report = (out / "report.md").read_text()
    assert "## step" in report and "samples ratio" in report
    c, m = by["2.0", "cRRT"], by["2.0", "mRRT"]
    ratio = float(m["n_samples"]) / float(c["n_samples"])
    line = next(x for x in report.splitlines() if x.startswith("| 2 | 40 |"))
    assert f"| {ratio:.2f} |" in line


@pytest.mark.slow  # 24 s / 16 s; the runner's Ray and resume tests cover both
def test_resume_after_a_partial_run_runs_only_the_rest(tmp_path, monkeypatch):
    out = tmp_path / "sweep"
    # a fresh model cache: the first run trains, the resumed one loads (same job params)
    cache = tmp_path / "models"
    argv = [*TINY, "--trials", "1", "--workers", "1", "--cache", str(cache), "--out", str(out)]
    assert run(argv) == 0
    full = _comparable(out)
    work = out.parent / f".{out.name}.work" / "records.jsonl"
    lines = work.read_text().splitlines(keepends=True)
    work.write_text("".join(lines[:3]))  # the header and 2 of 4 records: an interrupted run
    kept = {json.loads(x)["job_id"] for x in lines[1:3]}

    from robots.experiments.trial import TrialWorker

    ran = []
    original = TrialWorker.run
    monkeypatch.setattr(
        TrialWorker, "run", lambda self, job: ran.append(job.id) or original(self, job)
    )
    assert run([*argv, "--resume"]) == 0
    assert len(ran) == 2 and not set(ran) & kept
    assert_same_records(_comparable(out), full)
    sweep = json.loads((out / "sweep.json").read_text())
    assert sweep["n_resumed"] == 2


@pytest.mark.slow  # 24 s / 16 s; the runner's Ray and resume tests cover both
def test_a_sweep_on_ray_gives_the_local_records(tmp_path, cache):
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    base = [*TINY, "--trials", "1", "--cache", str(cache)]
    assert run([*base, "--workers", "1", "--out", str(tmp_path / "local")]) == 0
    assert run([*base, "--backend", "ray", "--workers", "2", "--out", str(tmp_path / "ray")]) == 0
    assert not ray.is_initialized()
    local, remote = _comparable(tmp_path / "local"), _comparable(tmp_path / "ray")
    assert len(local) == 4
    assert_same_records(local, remote)


def test_a_model_per_task_and_n_demos_prepared_once(tmp_path, monkeypatch):
    from robots.experiments.trial import TaskSetup
    from robots.runner import RunSummary

    calls, seen = [], {}

    def fake_prepare(task, cache_dir, *, robot=None, trajectories=None, **kw):
        calls.append((task.name, None if trajectories is None else tuple(trajectories)))
        n = len(calls)
        training = {"time_s": 1.0, "cached": n > 1, "key": "k"}
        return TaskSetup(task.name, None, f"model-{n}", 0.1, [0.0] * 10, [1.0] * 10,
                         [-1.0] * 10, [2.0] * 10, training=training)  # fmt: skip

    def fake_run(jobs, worker, cfg, context=None):
        seen["jobs"] = jobs
        return RunSummary(records=[], n_jobs=len(jobs))

    monkeypatch.setattr("robots.experiments.trial.prepare_task", fake_prepare)
    monkeypatch.setattr("robots.runner.run_jobs", fake_run)
    argv = ["--tasks", "step", "kick", "--grid", "n_demos=2,3", "--grid", "goal_bias=0.1,0.2",
            "--grid", "max_tilt_deg=25", "--trials", "2",
            "--out", str(tmp_path / "out")]  # fmt: skip
    assert run(argv) == 0
    assert calls == [("step", (0, 1)), ("step", (0, 1, 2)), ("kick", (0, 1)), ("kick", (0, 1, 2))]
    jobs = seen["jobs"]
    assert len(jobs) == 2 * 4 * 2 * 2 and len({j.id for j in jobs}) == len(jobs)
    by_id = {j.id: j.params for j in jobs}
    a = by_id["kick/n_demos=3,goal_bias=0.2,max_tilt_deg=25/mRRT/trial-001"]
    assert a["setup"]["checkpoint"] == "model-4" and a["seed"] == 1
    assert a["settings"]["goal_bias"] == 0.2 and a["rollout"] == {"max_tilt_deg": 25.0}
    assert a["setup"]["training"] == {"key": "k"}  # no timings nor cache flag in job params
    b = by_id["kick/n_demos=3,goal_bias=0.1,max_tilt_deg=25/cRRT/trial-000"]
    c = by_id["step/n_demos=2,goal_bias=0.2,max_tilt_deg=25/cRRT/trial-000"]
    assert (b["setup"]["checkpoint"], c["setup"]["checkpoint"]) == ("model-4", "model-1")
    rows = list(csv.DictReader((tmp_path / "out" / "points.csv").open()))
    assert len(rows) == 2 * 4 * 2 and all(r["trials"] == "0" for r in rows)
