"""`mrrt goals`: the held-out split, the targets, a miniature run in-process (CSV columns, an
unreachable target recorded, same seed same records), and bad arguments exiting 2."""

import csv
import json

import numpy as np
import pytest

from robots.demonstrations import load_family
from robots.exceptions import RobotError
from robots.experiments import goals
from robots.experiments.trial import swing_position
from robots.runner import read_records

ISSUE_COLUMNS = [
    "task", "target", "kind", "planner", "trial", "success", "executable", "task_error_mm",
    "n_samples", "n_invalid", "planning_time_s",
]  # fmt: skip


def test_family_split_kinds():
    train, held = goals.family_split("kick", (0.0, 0.045, 0.09))
    values = load_family("kick").parameters
    assert [values[i] for i in train] == [0.015, 0.03, 0.06, 0.075]
    assert [(values[i], k) for i, k in held] == [
        (0.0, "extrapolation"),
        (0.045, "interpolation"),
        (0.09, "extrapolation"),
    ]
    with pytest.raises(RobotError, match="not a family value"):
        goals.family_split("step", (0.033,))
    with pytest.raises(RobotError, match="at least 2"):
        goals.family_split("kick", load_family("kick").parameters[1:])
    with pytest.raises(RobotError, match="repeated"):
        goals.family_split("step", (0.02, 0.02))


def test_targets_are_the_held_out_demonstrations_feet(robot):
    """A target is the held-out demonstration's last swing-sole position in the stance frame,
    the same as MuJoCo's for the last sample placed on the stance foot."""
    demos = load_family("step")
    train, targets = goals.make_targets("step", (0.035, 0.05), robot)
    assert 7 not in train and 4 not in train and len(train) == 6
    for t in targets:
        want = swing_position(robot, demos.trajectories[t.index][-1], "r")
        assert np.abs(np.array(t.position) - want).max() < 1e-6, t
    assert [t.kind for t in targets] == ["interpolation", "extrapolation"]
    assert targets[1].position[0] > targets[0].position[0] + 0.01  # the longer step lands ahead


def test_lateral_targets_move_the_nominal_end_sideways(robot):
    """A lateral target is the nominal demonstration's end foot moved along y only."""
    demos = load_family("step")
    left, right = goals.lateral_targets("step", (-0.01, 0.01), robot)
    i = int(np.argmin(np.abs(np.array(demos.parameters) - 0.04)))  # the nominal step
    want = swing_position(robot, demos.trajectories[i][-1], "r")
    assert left.index == right.index == i and (left.kind, right.kind) == ("lateral", "lateral")
    assert np.abs(np.array(right.position) - want - [0, 0.01, 0]).max() < 1e-6
    assert np.abs(np.array(left.position) - want + [0, 0.01, 0]).max() < 1e-6
    assert goals.GoalsConfig().lateral == (-0.01, 0.01)
    with pytest.raises(RobotError, match="lateral"):
        goals.GoalsConfig(lateral=(0.01, 0.01))


def test_a_target_without_goal_gives_unsuccessful_rows():
    cfg = goals.GoalsConfig(tasks=("kick",), trials=2)
    t = goals.Target("kick", "kick_reach=0.09", "extrapolation", "kick_reach", 0.09, 6,
                     (0.07, 0.09, 0.03), (0.015, 0.075))  # fmt: skip
    g = {"status": "unreachable", "message": "unreachable: best error 7.5 mm", "error_mm": 7.5,
         "off_manifold": 0.0, "q": [0.0] * 10}  # fmt: skip
    plan = [{"setup": None, "train": [], "targets": [t], "goals": [g]}]
    assert goals.build_jobs(cfg, [{**plan[0], "setup": _fake_setup()}]) == []
    rows = goals.trial_rows(cfg, plan, {})
    assert len(rows) == 4 and not any(r["success"] or r["executable"] for r in rows)
    assert {r["exec_reason"] for r in rows} == {"no goal: unreachable: best error 7.5 mm"}
    assert {r["planner"] for r in rows} == {"cRRT", "mRRT"}


def _fake_setup():
    from robots.experiments.trial import TaskSetup

    z = [0.0] * 10
    return TaskSetup("kick", None, "/nowhere", 0.01, z, z, z, [1.0] * 10)


MINI = ["--tasks", "kick", "--holdout", "kick=0.045,0.09", "--trials", "1",
        "--max-iterations", "150", "--workers", "1", "--no-lateral"]  # fmt: skip


def _records(out):
    _, records, _ = read_records(out / "records.jsonl")
    return {r.job_id: r.comparable()["record"] for r in records}


@pytest.fixture(scope="module")
def mini(tmp_path_factory):
    out = tmp_path_factory.mktemp("goals") / "run"
    assert goals.main([*MINI, "--out", str(out)]) == 0
    first = {
        "records": _records(out),
        "csv": (out / "trials.csv").read_text(),
        "goals": json.loads((out / "goals.json").read_text()),
    }
    assert goals.main([*MINI, "--out", str(out), "--seed", "0"]) == 0  # again, model cached
    return out, first


@pytest.mark.slow  # a mini goals run (45 s); the goals' parts are tested above
def test_mini_run_outputs(mini):
    out, first = mini
    for name in ("trials.csv", "targets.csv", "summary.csv", "goals.json", "goals.png",
                 "report.md", "records.jsonl", "result_set.json"):  # fmt: skip
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert list(rows[0])[: len(ISSUE_COLUMNS)] == ISSUE_COLUMNS
    assert len(rows) == 2 * 2  # targets x planners x 1 trial
    assert {r["kind"] for r in rows} == {"interpolation", "extrapolation"}
    splits = first["goals"]["splits"]  # leave one out: a manifold per target
    assert [s["train"] for s in splits] == [[0, 1, 2, 4, 5, 6], [0, 1, 2, 3, 4, 5]]
    targets = [t for s in splits for t in s["targets"]]
    status = {t["label"]: t["goal"]["status"] for t in targets}
    assert status["kick_reach=0.045"] == "ok", targets
    for t in targets:  # the held-out demonstration itself, executed to its own target
        assert t["demonstration"]["task_error_mm"] >= 0 and t["demonstration"]["reason"]
    for r in rows:
        if r["goal_status"] != "ok":
            assert r["success"] == "False" and r["exec_reason"].startswith("no goal: ")
        elif r["success"] == "True":  # every found path was executed, with the target
            assert r["executable"] in ("True", "False") and r["exec_reason"]
            assert r["exec_reason"] != "no path" and r["end_support"]
            if r["executable"] == "True":
                assert float(r["task_error_mm"]) >= 0
    n_jobs = sum(t["goal"]["status"] == "ok" for t in targets) * 2
    assert len(first["records"]) == n_jobs
    report = (out / "report.md").read_text()
    assert "kick_reach=0.045" in report and "interpolation" in report


@pytest.mark.slow  # a mini goals run (45 s); the goals' parts are tested above
def test_same_seed_same_records(mini):
    """The second run (same seed, fresh records) gives the first run's records, timings aside,
    and the same CSV but for the planning times."""
    out, first = mini
    assert _records(out) == first["records"]

    def untimed(text):
        rows = list(csv.DictReader(text.splitlines()))
        return [{k: v for k, v in r.items() if not k.endswith("_time_s")} for r in rows]

    assert untimed((out / "trials.csv").read_text()) == untimed(first["csv"])  # no smoothness


@pytest.mark.parametrize(
    "argv",
    [
        ["--trials", "0"],
        ["--tasks", "walk"],
        ["--seed", "-1"],
        ["--max-iterations", "x"],
        ["--holdout", "kick=0.033"],
        ["--holdout", "kick"],
        ["--backend", "dask"],
    ],
)
def test_bad_arguments_exit_2(argv, tmp_path, capsys):
    assert goals.main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert "error:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_bad_output_or_runner_flags_exit_2_before_work(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert goals.main(["--out", str(f)]) == 2
    assert goals.main(["--address", "auto", "--out", str(tmp_path / "o")]) == 2
    assert "needs --runner ray" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_quick_run(tmp_path):
    out = tmp_path / "quick"
    assert goals.main(["--quick", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert len(rows) == 3 * 3 * 2 * 2  # tasks x (2 family + 1 lateral) targets x planners x trials
    assert list(rows[0])[: len(ISSUE_COLUMNS)] == ISSUE_COLUMNS


@pytest.mark.slow  # a mini goals run (45 s); the goals' parts are tested above
def test_resume_keeps_the_finished_trials(mini, capsys):
    """--resume after a complete run runs nothing again and writes the same records."""
    out, first = mini
    before = (out / "records.jsonl").read_text()
    assert goals.main([*MINI, "--out", str(out), "--resume"]) == 0
    assert (out / "records.jsonl").read_text() == before
