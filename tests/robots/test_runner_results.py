"""Result sets (robots.runner.results): swapped in whole, never mixed by a kill, never written
through a planted symlink, and an unusable output folder refused before any work."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from robots.runner import (
    OutputDirError,
    ResultSet,
    RunnerConfig,
    RunnerError,
    check_output_dir,
    run_jobs,
)
from robots.runner import results as results_module
from robots.runner.results import read_result_set
from robots.runner.testing import SeededWorker, toy_jobs

ROOT = Path(__file__).resolve().parents[2]


def _write_set(out, tag, n=3, **kw):
    rs = ResultSet(out, run_id=tag, **kw)
    for i in range(n):
        rs.write_text(f"f{i}.txt", tag)
    rs.write_json("plots/meta.json", {"tag": tag})
    return rs.commit(f"report {tag}")


def _contents(out: Path) -> dict:
    return {str(p.relative_to(out)): p.read_text() for p in sorted(out.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_a_new_set_replaces_the_old_one_whole(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(results_module, "_exchange", lambda a, b: False)
    out = tmp_path / "out"
    _write_set(out, "A", n=4)
    _write_set(out, "B", n=2)
    files = _contents(out)
    assert set(files) == {"f0.txt", "f1.txt", "plots/meta.json", "result_set.json", "report.md"}
    assert files["f0.txt"] == "B" and files["report.md"] == "report B"
    assert read_result_set(out)["run_id"] == "B"
    leftovers = [p.name for p in tmp_path.iterdir() if p.name not in ("out", ".out.work")]
    assert leftovers == [".out.previous"]  # set A, kept whole for recovery
    assert _contents(tmp_path / ".out.previous")["f3.txt"] == "A"


def test_the_records_live_outside_the_set_and_are_copied_in(tmp_path):
    out = tmp_path / "out"
    rs = ResultSet(out, run_id="A")
    assert not rs.records_path.is_relative_to(out)
    summary = run_jobs(
        toy_jobs(3), SeededWorker, RunnerConfig(records_path=rs.records_path, progress=False)
    )
    rs.write_text("table.md", f"{summary.n_ok} ok")
    rs.commit("report")
    assert (out / "records.jsonl").read_bytes() == rs.records_path.read_bytes()
    assert "records.jsonl" in read_result_set(out)["files"]
    # a later run resumes from the stable records path
    rs2 = ResultSet(out, run_id="B")
    again = run_jobs(
        toy_jobs(3),
        SeededWorker,
        RunnerConfig(records_path=rs2.records_path, resume=True, progress=False),
    )
    assert again.n_resumed == 3
    rs2.abort()
    assert read_result_set(out)["run_id"] == "A"


def test_a_kill_while_writing_leaves_the_old_set_untouched(tmp_path):
    out = tmp_path / "out"
    _write_set(out, "A", n=5)
    before = _contents(out)
    script = (
        "import sys, time\n"
        "from robots.runner import ResultSet\n"
        "rs = ResultSet(sys.argv[1], run_id='B')\n"
        "for i in range(200):\n"
        "    rs.write_text(f'f{i}.txt', 'B')\n"
        "    if i == 3: print('writing', flush=True)\n"
        "    time.sleep(0.05)\n"
        "rs.commit('report B')\n"
    )
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.Popen(
        [sys.executable, "-c", script, str(out)], env=env, stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "writing"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert _contents(out) == before  # not one file of run B
    staging = list(tmp_path.glob(".out.staging-*"))
    assert len(staging) == 1  # what the killed run left, beside the set
    rs = ResultSet(out, run_id="C")  # the next run clears it
    assert [p for p in tmp_path.glob(".out.staging-*") if p != rs.staging] == []
    rs.abort()


def test_a_symlink_planted_in_the_output_folder_is_refused_and_not_followed(tmp_path):
    out = tmp_path / "out"
    _write_set(out, "A")
    outside = tmp_path / "outside"
    outside.mkdir()
    victim = outside / "victim.md"
    victim.write_text("precious")
    (out / "report.md").unlink()
    (out / "report.md").symlink_to(victim)
    (out / "plots").rename(tmp_path / "plots-moved")
    (out / "plots").symlink_to(outside, target_is_directory=True)
    with pytest.raises(OutputDirError, match="'plots', 'report.md'"):
        _write_set(out, "B")
    assert victim.read_text() == "precious" and sorted(os.listdir(outside)) == ["victim.md"]
    assert (out / "report.md").is_symlink() and (out / "plots").is_symlink()  # left as found


def test_symlinks_in_place_of_the_folders_and_the_records_are_refused(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    link = tmp_path / "out"
    link.symlink_to(target, target_is_directory=True)
    with pytest.raises(OutputDirError, match="is a symlink"):
        ResultSet(link)
    (tmp_path / ".o2.work").symlink_to(target, target_is_directory=True)
    with pytest.raises(OutputDirError, match="work folder"):
        ResultSet(tmp_path / "o2")
    rs = ResultSet(tmp_path / "o3")
    rs.records_path.symlink_to(target / "records.jsonl")
    with pytest.raises(RunnerError, match="symlink"):
        run_jobs(toy_jobs(1), SeededWorker, RunnerConfig(records_path=rs.records_path))
    assert not (target / "records.jsonl").exists()
    rs.abort()


def test_an_unusable_output_folder_is_refused_before_any_work(tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(OutputDirError, match="is a file"):
        check_output_dir(a_file)
    with pytest.raises(OutputDirError, match="not a folder"):
        check_output_dir(a_file / "out")
    with pytest.raises(OutputDirError, match="not writable"):
        check_output_dir("/proc/h7-results")  # not writable even for root
    assert check_output_dir(tmp_path / "new" / "out") == tmp_path / "new" / "out"
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            with pytest.raises(OutputDirError, match="not writable"):
                check_output_dir(ro / "out")
        finally:
            ro.chmod(0o700)


def test_names_the_report_and_a_second_run_on_one_folder(tmp_path):
    rs = ResultSet(tmp_path / "out")
    for bad in ("../x", "/etc/x", "a/../../x", ""):
        with pytest.raises(RunnerError, match="relative path"):
            rs.write_text(bad, "x")
    with pytest.raises(RunnerError, match="is the report"):
        rs.write_text("report.md", "x")
    with pytest.raises(OutputDirError, match="in use by another run"):
        ResultSet(tmp_path / "out")
    rs.write_text("a.txt", "1")
    rs.commit("r")
    with pytest.raises(RunnerError, match="already committed"):
        rs.write_text("b.txt", "2")
    manifest = json.loads((tmp_path / "out" / "result_set.json").read_text())
    assert manifest["files"] == ["a.txt"] and manifest["report"] == "report.md"
