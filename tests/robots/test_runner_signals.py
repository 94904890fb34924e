"""Signals to a real sweep process: SIGTERM to the parent, or Ctrl-C (SIGINT to the process
group), leave no worker or resource-tracker process behind, exit non-zero, and leave a records
file that a resumed run completes."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from robots.runner import RunnerConfig, read_records, run_jobs
from robots.runner.testing import SeededWorker, toy_jobs

ROOT = Path(__file__).resolve().parents[2]
N_JOBS, SLEEP = 12, 0.3


def _env():
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{ROOT}{os.pathsep}{path}"}


def _n_records(path: Path) -> int:
    if not path.exists():
        return 0
    return max(0, path.read_bytes().count(b"\n") - 1)


@pytest.mark.parametrize(
    "how, backend",
    [
        ("sigterm-parent", "local"),
        ("sigint-group", "local"),
        pytest.param("sigterm-parent", "ray", marks=pytest.mark.slow),  # about 30 s
    ],
)
def test_a_signal_leaves_no_orphans_and_a_resumable_file(tmp_path, how, backend):
    if backend == "ray":
        pytest.importorskip("ray")
    records = tmp_path / "records.jsonl"
    cmd = [sys.executable, "-m", "robots.runner.testing", "--records", str(records),
           "--jobs", str(N_JOBS), "--sleep", str(SLEEP), "--workers", "2",
           "--backend", backend]  # fmt: skip
    proc = subprocess.Popen(
        cmd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        for _ in range(1200):  # up to about 2 min on a loaded machine: an iteration budget
            if _n_records(records) >= 2 or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        children = psutil.Process(proc.pid).children(recursive=True)
        names = [" ".join(c.cmdline()) for c in children]
        if backend == "local":
            assert len(children) >= 3, names  # two pool workers and the resource tracker
            assert any("resource_tracker" in n for n in names), names
        else:
            assert any("raylet" in n for n in names), names
        if how == "sigterm-parent":
            os.kill(proc.pid, signal.SIGTERM)
            expected = 128 + signal.SIGTERM
        else:
            os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
            expected = 128 + signal.SIGINT
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == expected, err.decode()[-2000:]
    assert b"run interrupted by SIG" in err and b"resume=True" in err
    _, alive = psutil.wait_procs(children, timeout=30)
    assert not alive, [" ".join(p.cmdline()) for p in alive]

    header, done, torn = read_records(records)
    assert torn is None and 2 <= len(done) < N_JOBS
    resumed = run_jobs(
        toy_jobs(N_JOBS, SLEEP),
        SeededWorker,
        RunnerConfig(records_path=records, resume=True, progress=False),
    )
    assert resumed.complete and resumed.n_failed == 0 and resumed.n_resumed == len(done)
