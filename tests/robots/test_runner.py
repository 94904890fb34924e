"""The sweep runner (robots.runner) with a tiny seeded worker: equal records for any worker
count, resume, torn lines, foreign records files, crashed and raising workers."""

import json
import math

import pytest
import torch

from robots.runner import (
    Job,
    RecordsMismatchError,
    RunnerConfig,
    RunnerError,
    WorkerSetupError,
    read_records,
    run_jobs,
    strip_timings,
)
from robots.runner.testing import SeededWorker, toy_jobs


class CountingWorker(SeededWorker):
    """In-process only: remembers which jobs it ran."""

    ran: list = []

    def run(self, job):
        CountingWorker.ran.append(job.id)
        return super().run(job)


class BrokenSetupWorker(SeededWorker):
    def setup(self, context):
        raise OSError("no robot here")


def _cfg(tmp_path=None, **kw):
    kw.setdefault("progress", False)
    if tmp_path is not None:
        kw.setdefault("records_path", tmp_path / "records.jsonl")
    return RunnerConfig(**kw)


def _comparable(summary):
    return [r.comparable() for r in summary.records]


def test_job_and_config_validation():
    with pytest.raises(RunnerError, match="non-empty string"):
        Job("", {})
    with pytest.raises(RunnerError, match="JSON-serialisable"):
        Job("a", {"x": object()})
    with pytest.raises(RunnerError, match="finite"):
        Job("a", {"x": math.nan})
    assert Job("a", {"x": (1, 2)}).params == {"x": [1, 2]}  # normalised through JSON
    with pytest.raises(RunnerError, match="duplicated job id 'a'"):
        run_jobs([Job("a"), Job("a")], SeededWorker, _cfg())
    with pytest.raises(RunnerError, match="backend='dask' is not one of"):
        RunnerConfig(backend="dask")
    with pytest.raises(RunnerError, match="workers=0"):
        RunnerConfig(workers=0)
    with pytest.raises(RunnerError, match="retries=-1"):
        RunnerConfig(retries=-1)
    with pytest.raises(RunnerError, match="for backend='ray' only"):
        RunnerConfig(address="auto")
    with pytest.raises(RunnerError, match="needs a records_path"):
        RunnerConfig(resume=True)


def test_strip_timings_at_any_depth():
    rec = {"a": 1, "run_time_s": 2.0, "b": {"solve_time_s": 3, "c": [{"x_time_s": 1, "y": 2}]}}
    assert strip_timings(rec) == {"a": 1, "b": {"c": [{"y": 2}]}}


def test_one_and_two_workers_give_the_same_records_in_job_order(tmp_path):
    jobs = toy_jobs(6)
    jobs.reverse()  # job order, not id order or completion order
    one = run_jobs(jobs, SeededWorker, _cfg(tmp_path / "1", workers=1))
    two = run_jobs(jobs, SeededWorker, _cfg(tmp_path / "2", workers=2))
    assert [r.job_id for r in two.records] == [j.id for j in jobs]
    assert one.complete and two.complete and two.n_failed == 0
    assert _comparable(one) == _comparable(two)
    # the streamed file holds the same records as the summary
    _, from_file, torn = read_records(two.records_path)
    assert torn is None
    by_id = {r.job_id: r.comparable() for r in from_file}
    assert [by_id[j.id] for j in jobs] == _comparable(two)


def test_in_process_run_restores_process_state(tmp_path):
    threads = torch.get_num_threads()
    dtype = torch.get_default_dtype()
    jobs = [Job("t", {"seed": 1, "threads": threads + 1})]
    summary = run_jobs(jobs, SeededWorker, _cfg(workers=1))
    assert summary.n_ok == 1
    assert torch.get_num_threads() == threads
    assert torch.get_default_dtype() == dtype


def test_resume_runs_only_the_missing_jobs(tmp_path):
    jobs = toy_jobs(8)
    full = run_jobs(jobs, CountingWorker, _cfg(tmp_path))
    path = full.records_path
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:4]))  # the header and 3 records: as if killed after 3 jobs
    CountingWorker.ran.clear()
    resumed = run_jobs(jobs, CountingWorker, _cfg(tmp_path, resume=True))
    assert resumed.n_resumed == 3
    assert CountingWorker.ran == [j.id for j in jobs[3:]]
    assert _comparable(resumed) == _comparable(full)
    CountingWorker.ran.clear()
    again = run_jobs(jobs, CountingWorker, _cfg(tmp_path, resume=True))
    assert CountingWorker.ran == [] and again.n_resumed == 8
    assert _comparable(again) == _comparable(full)


def test_a_torn_last_line_is_dropped_on_resume(tmp_path):
    jobs = toy_jobs(4)
    full = run_jobs(jobs, SeededWorker, _cfg(tmp_path))
    path = full.records_path
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:3]) + lines[3][:40])  # job 3's line cut mid-write
    with pytest.warns(UserWarning, match="torn last line"):
        resumed = run_jobs(jobs, SeededWorker, _cfg(tmp_path, resume=True))
    assert resumed.dropped_torn_line and resumed.n_resumed == 2
    assert _comparable(resumed) == _comparable(full)
    header, records, torn = read_records(path)
    assert torn is None and len(records) == 4  # the torn bytes are gone, every line parses


def test_damage_before_the_last_line_is_refused(tmp_path):
    full = run_jobs(toy_jobs(3), SeededWorker, _cfg(tmp_path))
    lines = full.records_path.read_text().splitlines(keepends=True)
    lines[1] = lines[1][:20] + "\n"
    full.records_path.write_text("".join(lines))
    with pytest.raises(RecordsMismatchError, match="line 2 is not valid JSON"):
        run_jobs(toy_jobs(3), SeededWorker, _cfg(tmp_path, resume=True))


def test_a_records_file_of_another_sweep_is_refused(tmp_path):
    run_jobs(toy_jobs(3), SeededWorker, _cfg(tmp_path))
    with pytest.raises(RecordsMismatchError, match="not of this sweep"):
        run_jobs(toy_jobs(4), SeededWorker, _cfg(tmp_path, resume=True))
    # a named sweep may grow, but a job's params may not change under it
    run_jobs(toy_jobs(3), SeededWorker, _cfg(tmp_path, sweep="abl"))
    grown = run_jobs(toy_jobs(5), SeededWorker, _cfg(tmp_path, sweep="abl", resume=True))
    assert grown.n_resumed == 3 and grown.complete
    changed = [Job(j.id, {**j.params, "n": 7}) for j in toy_jobs(3)]
    with pytest.raises(RecordsMismatchError, match="params hash"):
        run_jobs(changed, SeededWorker, _cfg(tmp_path, sweep="abl", resume=True))
    other = tmp_path / "other.jsonl"
    other.write_text(json.dumps({"hello": 1}) + "\n")
    with pytest.raises(RecordsMismatchError, match="not a runner records file"):
        run_jobs(toy_jobs(3), SeededWorker, _cfg(records_path=other, resume=True))


def test_a_raising_worker_gives_a_failure_record_and_a_broken_setup_raises(tmp_path):
    jobs = [*toy_jobs(2), Job("bad", {"raise": True})]
    summary = run_jobs(jobs, SeededWorker, _cfg(tmp_path))
    assert summary.complete and summary.n_ok == 2
    (bad,) = summary.failures
    assert bad.job_id == "bad" and bad.attempts == 1 and "ValueError" in bad.error
    with pytest.raises(WorkerSetupError, match="no robot here"):
        run_jobs(toy_jobs(1), BrokenSetupWorker, _cfg())


def test_a_dead_worker_is_retried_once_then_reported_failed(tmp_path):
    """Two pool workers; one job always kills its process, one only on its first attempt."""
    marker = tmp_path / "exit-once"
    jobs = [
        *toy_jobs(3),
        Job("dies", {"exit": True}),
        Job("dies-once", {"seed": 5, "exit_once_marker": str(marker)}),
    ]
    summary = run_jobs(jobs, SeededWorker, _cfg(tmp_path, workers=2, retries=1))
    assert summary.complete, "a job was dropped"
    recs = summary.by_id()
    assert recs["dies"].status == "failed" and recs["dies"].attempts == 2
    assert "exited with status 3" in recs["dies"].error and "attempt 2 of 2" in recs["dies"].error
    assert recs["dies-once"].ok and recs["dies-once"].attempts == 2
    assert all(recs[j.id].ok and recs[j.id].attempts == 1 for j in toy_jobs(3))
    _, from_file, _ = read_records(summary.records_path)
    assert {r.job_id: r.status for r in from_file}["dies"] == "failed"


def test_the_progress_bar_shows_jobs_done_and_failures(capsys):
    jobs = [*toy_jobs(2), Job("bad", {"raise": True})]
    run_jobs(jobs, SeededWorker, RunnerConfig(progress=True))
    err = capsys.readouterr().err
    assert "3/3" in err and "failed=1" in err, err


def test_two_runs_never_share_a_records_file(tmp_path):
    from robots.runner import RecordsFile

    jobs = toy_jobs(2)
    with RecordsFile.open(tmp_path / "r.jsonl", sweep="s", jobs=jobs, resume=False):
        with pytest.raises(RunnerError, match="in use by another run"):
            run_jobs(jobs, SeededWorker, _cfg(records_path=tmp_path / "r.jsonl", sweep="s"))
    assert run_jobs(jobs, SeededWorker, _cfg(records_path=tmp_path / "r.jsonl")).complete
