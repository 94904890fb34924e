"""Fault injection: SIGTERM while `mrrt table1` trains its manifold leaves no half-written
model, no results folder and no process behind, and the next run trains and completes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import torchmanifold

ROOT = Path(__file__).resolve().parents[2]
ARGS = ["table1", "--tasks", "step", "--trials", "1", "--max-iterations", "30", "--no-render"]


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(p.name))
    return out


@pytest.mark.parametrize("workers", ["1", pytest.param("2", marks=pytest.mark.slow)])  # 30 s
def test_sigterm_during_training_leaves_nothing_half_written(tmp_path, workers):
    out, models = tmp_path / "table1", tmp_path / "models"
    cmd = [sys.executable, "-m", "robots.experiments", *ARGS, "--workers", workers]
    cmd += ["--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, text=True)
    try:
        for line in proc.stdout:  # the line printed just before training starts
            if line.startswith("preparing task step"):
                break
        time.sleep(0.5)  # training takes seconds: the signal lands inside fit_lsml
        children = _children(proc.pid)
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    assert rc != 0
    assert not out.exists(), "an interrupted run must not leave a results folder"
    leftovers = [p for p in models.rglob("*") if p.is_file()] if models.exists() else []
    for p in leftovers:  # anything left must be a whole, verified checkpoint
        assert p.suffix == ".safetensors", p
        torchmanifold.load(p)
    assert not [c for c in children if Path(f"/proc/{c}").exists()]
    again = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (out / "report.md").is_file()
