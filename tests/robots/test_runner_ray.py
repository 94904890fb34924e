"""The Ray backend: a local Ray instance (2 CPUs) gives the local backend's records, replaces a
dead actor, and leaves no Ray process behind; without Ray, a clear error."""

import sys
import time

import psutil
import pytest

from robots.runner import BackendUnavailableError, Job, RunnerConfig, run_jobs
from robots.runner.testing import SeededWorker, toy_jobs


def test_without_ray_the_error_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(BackendUnavailableError, match=r"\[distributed\] extra"):
        run_jobs(toy_jobs(1), SeededWorker, RunnerConfig(backend="ray", progress=False))


def test_ray_records_equal_local_ones_and_a_dead_actor_is_retried(tmp_path):
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    jobs = toy_jobs(5)
    local = run_jobs(jobs, SeededWorker, RunnerConfig(progress=False))
    dies_once = Job("dies-once", {"seed": 9, "exit_once_marker": str(tmp_path / "marker")})
    cfg = RunnerConfig(
        backend="ray", workers=2, records_path=tmp_path / "r.jsonl", progress=False, retries=1
    )
    remote = run_jobs([*jobs, dies_once], SeededWorker, cfg)
    assert remote.complete and remote.n_failed == 0
    assert [r.comparable() for r in remote.records[:5]] == [r.comparable() for r in local.records]
    assert remote.by_id()["dies-once"].attempts == 2
    assert not ray.is_initialized()  # the local instance it started is shut down
    for _ in range(100):  # Ray's processes may take a moment to exit: an iteration budget
        left = _ray_children()
        if not left:
            break
        time.sleep(0.1)
    assert not left, left


def _ray_children() -> list[str]:
    """Command lines of this process's descendants that belong to Ray (raylet, gcs_server, ...)."""
    found = []
    for p in psutil.Process().children(recursive=True):
        try:
            cmd = " ".join(p.cmdline())
        except psutil.Error:  # exited meanwhile
            continue
        if "ray" in cmd.lower() or "gcs_server" in cmd:
            found.append(cmd)
    return found
