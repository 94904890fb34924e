"""First contact: ``mrrt --help``, every subcommand's ``--help`` and a bad argument answer
without loading torch, MuJoCo or Numba (each in a fresh process, read from ``-X importtime``).
The time it takes is a benchmark (benchmarks/bench_cli.py), not a test."""

import re
import subprocess
import sys

import pytest

from robots.experiments.cli import DEMOS_COMMANDS, SUBCOMMANDS

HEAVY = ("torch", "mujoco", "numba")
CASES = (
    [(["--help"], 0)]
    + [([c, "--help"], 0) for c in SUBCOMMANDS]
    + [(["demos", c, "--help"], 0) for c in DEMOS_COMMANDS]
    + [
        (["table1", "--trials", "0"], 2),
        (["plan", "--planner", "rrt*"], 2),
        (["fit", "no-such-demos.json", "-o", "m.safetensors"], 2),
        (["nosuchcommand"], 2),
    ]
)


def _imported(stderr: str) -> set[str]:
    """Top-level packages in ``-X importtime``'s report ("import time: self | total | name")."""
    names = re.findall(r"^import time:\s+\d+ \|\s+\d+ \|\s+(\S+)\s*$", stderr, re.M)
    return {n.split(".")[0] for n in names}


@pytest.mark.parametrize(
    "argv, code", CASES, ids=lambda a: " ".join(a) if isinstance(a, list) else str(a)
)
def test_answers_without_heavy_imports(argv, code, tmp_path):
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "robots.experiments", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert out.returncode == code, out.stderr[-2000:]
    imported = _imported(out.stderr)
    assert "robots" in imported  # the report was read
    assert not imported & set(HEAVY), sorted(imported & set(HEAVY))
    if code == 0:
        assert "usage: mrrt" in out.stdout
    else:
        assert "error:" in out.stderr


def test_the_import_report_is_read():
    """The check above would see torch if it were imported (it must be able to fail)."""
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import torch"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "torch" in _imported(out.stderr)
