"""Output folders are never destroyed: ``--out`` may be new, empty or an earlier result set;
a folder of a user's files, or one inside the installed packages, is refused before any work
and keeps every file; a commit keeps the replaced set as ``.<name>.previous``."""

import json
from pathlib import Path

import pytest

import robots
from robots.experiments.cli import main
from robots.runner import OutputDirError, ResultSet, check_output_dir
from robots.runner.results import foreign_entries, read_result_set

PACKAGE = Path(robots.__file__).resolve().parent


def _user_folder(root: Path) -> Path:
    d = root / "thesis"
    (d / "sub").mkdir(parents=True)
    (d / "thesis.tex").write_text("\\chapter{Results}")
    (d / "sub" / "data.csv").write_text("a,b\n1,2\n")
    return d


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _commit(out: Path, tag: str) -> Path:
    rs = ResultSet(out, run_id=tag)
    rs.write_text("table.md", tag)
    rs.write_text("plots/a.txt", tag)
    return rs.commit(f"report {tag}")


def test_a_folder_of_user_files_is_refused_and_keeps_every_file(tmp_path):
    d = _user_folder(tmp_path)
    before = _snapshot(tmp_path)
    with pytest.raises(OutputDirError, match="not a result set.*'sub', 'thesis.tex'"):
        ResultSet(d)
    assert _snapshot(tmp_path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]  # no work folder either


def test_a_new_or_empty_folder_and_an_earlier_set_are_accepted(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert check_output_dir(empty) == empty
    assert check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()  # the check alone writes nothing
    _commit(empty, "A")
    assert check_output_dir(empty) == empty
    assert read_result_set(empty)["format"] == "manifold-rrt.result-set"


def test_a_result_set_with_an_added_file_is_refused(tmp_path):
    out = _commit(tmp_path / "out", "A")
    (out / "my notes.txt").write_text("keep me")
    with pytest.raises(OutputDirError, match="files it did not write.*my notes.txt"):
        ResultSet(out)
    assert (out / "my notes.txt").read_text() == "keep me"


def test_a_symlink_in_a_result_set_is_foreign(tmp_path):
    out = _commit(tmp_path / "out", "A")
    (out / "link").symlink_to(tmp_path)
    assert foreign_entries(out) == ["link"]
    with pytest.raises(OutputDirError, match="'link'"):
        ResultSet(out)


def test_the_replaced_set_is_kept_as_previous(tmp_path):
    out = tmp_path / "out"
    _commit(out, "A")
    _commit(out, "B")
    previous = tmp_path / ".out.previous"
    assert read_result_set(previous)["run_id"] == "A"
    assert (previous / "table.md").read_text() == "A" and (out / "table.md").read_text() == "B"
    _commit(out, "C")  # A's files go, B's become the previous set
    assert read_result_set(previous)["run_id"] == "B"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".out.previous", ".out.work", "out"]


def test_a_file_added_to_the_previous_set_survives_the_next_commit(tmp_path):
    out = tmp_path / "out"
    _commit(out, "A")
    _commit(out, "B")
    (tmp_path / ".out.previous" / "plots" / "mine.png").write_bytes(b"png")
    _commit(out, "C")
    (kept,) = tmp_path.glob(".out.previous-C-*")
    assert (kept / "plots" / "mine.png").read_bytes() == b"png"
    assert sorted(str(p.relative_to(kept)) for p in kept.rglob("*") if p.is_file()) == [
        "plots/mine.png"
    ]  # only what no result set wrote
    assert read_result_set(tmp_path / ".out.previous")["run_id"] == "B"


def test_a_file_put_into_the_set_during_a_run_is_kept_in_the_previous_set(tmp_path, capsys):
    out = _commit(tmp_path / "out", "A")
    rs = ResultSet(out, run_id="B")
    (out / "late.txt").write_text("written while B ran")
    rs.commit("report B")
    assert (tmp_path / ".out.previous" / "late.txt").read_text() == "written while B ran"
    assert "late.txt" in capsys.readouterr().err


def test_a_set_written_before_the_format_field_is_recognised(tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    (out / "report.md").write_text("old report")
    (out / "t.csv").write_text("x")
    manifest = {"run_id": "r0", "files": ["t.csv"], "report": "report.md"}
    (out / "result_set.json").write_text(json.dumps(manifest))
    assert foreign_entries(out) == []
    _commit(out, "new")
    assert (tmp_path / ".old.previous" / "t.csv").read_text() == "x"


@pytest.mark.parametrize("inside", ["data/ablations", "data/demonstrations", "experiments/x"])
def test_a_folder_inside_the_installed_package_is_refused(inside):
    with pytest.raises(OutputDirError, match="inside the installed package"):
        check_output_dir(PACKAGE / inside)


def test_a_lock_file_that_is_a_symlink_loop_is_refused_in_one_line(tmp_path):
    work = tmp_path / ".out.work"
    work.mkdir()
    (work / "lock").symlink_to(work / "lock")
    with pytest.raises(OutputDirError, match="lock file .* symlink"):
        ResultSet(tmp_path / "out")


# ----------------------------------------------------------------------------------- the CLI


@pytest.mark.parametrize(
    "argv",
    [
        ["table1", "--quick", "--tasks", "step", "--trials", "1", "--out"],
        ["goals", "--quick", "--tasks", "step", "--out"],
        ["sweep", "--tasks", "step", "--trials", "1", "--out"],
    ],
    ids=["table1", "goals", "sweep"],
)
def test_an_experiment_refuses_a_folder_of_user_files(tmp_path, capsys, argv):
    d = _user_folder(tmp_path)
    before = _snapshot(tmp_path)
    assert main([*argv, str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a result set" in err[0] and "thesis.tex" in err[0], err
    assert _snapshot(tmp_path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


@pytest.mark.parametrize(
    "argv",
    [
        ["table1", "--quick", "--tasks", "step", "--out", "{pkg}/data/ablations"],
        ["sweep", "--tasks", "step", "--out", "{pkg}/data/ablations"],
        ["goals", "--quick", "--out", "{pkg}/data"],
        ["fit", "step", "-o", "{pkg}/data/step.safetensors"],
        ["plan", "--demos", "step", "-o", "{pkg}/data/path.json"],
        ["plan", "--demos", "step", "--cache", "{pkg}/data/models"],
        ["execute", "{demos}", "--export", "{pkg}/data/traj.csv"],
        ["demos", "import", "{csv}", "-o", "{pkg}/data/mine.json"],
        ["demos", "plot", "step", "-o", "{pkg}/data/step.png"],
        ["demos", "generate", "--out", "{pkg}/data/ablations"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_no_subcommand_writes_inside_the_installed_package(tmp_path, capsys, argv):
    before = _snapshot(PACKAGE)
    csv_file = tmp_path / "a.csv"
    csv_file.write_text("x\n1\n")
    demos = PACKAGE / "data" / "demonstrations" / "step.json"
    fill = {"pkg": str(PACKAGE), "csv": str(csv_file), "demos": str(demos)}
    assert main([a.format(**fill) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "inside the installed package" in err[0], err
    assert _snapshot(PACKAGE) == before


@pytest.mark.parametrize(
    "argv",
    [
        ["fit", "step", "-o", "{d}"],
        ["plan", "--demos", "step", "-o", "{d}"],
        ["plan", "--demos", "step", "--csv", "{d}"],
        ["execute", "{demos}", "--export", "{d}"],
        ["execute", "{demos}", "--gif", "{d}"],
        ["demos", "import", "{d}/thesis.tex", "-o", "{d}"],
        ["demos", "plot", "step", "-o", "{d}"],
        ["plan", "--demos", "step", "--cache", "{d}/thesis.tex"],
        ["sweep", "--tasks", "step", "--cache", "{d}/thesis.tex"],
    ],
    ids=lambda a: " ".join(a[:3]),
)
def test_a_file_output_never_replaces_a_folder_or_writes_into_a_file(tmp_path, capsys, argv):
    d = _user_folder(tmp_path)
    before = _snapshot(tmp_path)
    demos = PACKAGE / "data" / "demonstrations" / "step.json"
    assert main([a.format(d=d, demos=demos) for a in argv]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert _snapshot(tmp_path) == before


def test_export_refuses_to_overwrite_a_sidecar_that_is_not_a_trajectory(tmp_path, capsys):
    (tmp_path / "traj.json").write_text('{"my": "settings"}')
    demos = PACKAGE / "data" / "demonstrations" / "step.json"
    assert main(["execute", str(demos), "--export", str(tmp_path / "traj.csv")]) == 2
    assert "sidecar" in capsys.readouterr().err
    assert (tmp_path / "traj.json").read_text() == '{"my": "settings"}'


def test_demos_generate_refuses_to_overwrite_a_file_that_is_not_a_demonstration(tmp_path, capsys):
    (tmp_path / "step.json").write_text('{"my": "step"}')
    assert main(["demos", "generate", "--only", "step", "--out", str(tmp_path)]) == 2
    assert "not a demonstration file" in capsys.readouterr().err
    assert (tmp_path / "step.json").read_text() == '{"my": "step"}'


def test_a_tampered_manifest_cannot_point_outside_its_folder(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = _commit(tmp_path / "out", "A")
    manifest = json.loads((out / "result_set.json").read_text())
    manifest["files"].append("../victim.txt")
    (out / "result_set.json").write_text(json.dumps(manifest))
    with pytest.raises(OutputDirError, match="not a result set"):
        ResultSet(out)
    previous = tmp_path / ".out.previous"
    out.rename(previous)  # as if it were the previous set at the next commit
    _commit(tmp_path / "out", "B")
    _commit(tmp_path / "out", "C")
    assert victim.read_text() == "precious"


def test_a_home_folder_is_not_walked_whole(tmp_path):
    for i in range(50):
        (tmp_path / f"f{i}").write_text("x")
    assert len(foreign_entries(tmp_path, limit=4)) == 4


def test_a_folder_link_planted_in_the_previous_set_is_never_deleted_through(tmp_path):
    out = tmp_path / "out"
    _commit(out, "A")
    _commit(out, "B")  # A is the previous set; it owns plots/a.txt
    victim_dir = tmp_path / "mine"
    victim_dir.mkdir()
    (victim_dir / "a.txt").write_text("precious")
    previous = tmp_path / ".out.previous"
    for f in (previous / "plots").iterdir():
        f.unlink()
    (previous / "plots").rmdir()
    (previous / "plots").symlink_to(victim_dir, target_is_directory=True)
    _commit(out, "C")  # A's files go, but nothing through the link
    assert (victim_dir / "a.txt").read_text() == "precious"
    kept = [p for p in tmp_path.iterdir() if p.name.startswith(".out.previous-C-")]
    assert len(kept) == 1 and (kept[0] / "plots").is_symlink()  # the link, kept as found


def test_two_leftover_previous_sets_in_one_run_get_distinct_names(tmp_path):
    """Killed two-rename swaps leave old sets (.out.old-*) that the next run keeps as previous
    sets; with files no set wrote in each, one run renames several aside: none is lost."""
    import shutil

    out = tmp_path / "out"
    _commit(out, "0")
    for tag in ("A", "B", "C"):
        _commit(out, tag)
        (tmp_path / ".out.previous" / f"note-{tag}.txt").write_text(tag)
        if tag != "C":
            shutil.copytree(tmp_path / ".out.previous", tmp_path / f".out.old-{tag}")
    rs = ResultSet(out, run_id="D")  # recovers both old sets
    rs.commit("report D")
    notes = {p.name for p in tmp_path.rglob("note-*.txt")}  # the old sets were copies
    assert notes == {"note-A.txt", "note-B.txt", "note-C.txt"}, notes  # none lost
