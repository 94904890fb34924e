"""First contact: ``mrrt --help`` against ``python -c "import torch"``, in fresh processes.

Each command runs ``REPEATS`` times, interleaved, in this environment; the medians and their
ratio are printed against the target (``mrrt --help`` at most half of torch's import).

    .venv/bin/python benchmarks/bench_cli.py
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

REPEATS = 7
COMMANDS = {
    "mrrt --help": [sys.executable, "-m", "robots.experiments", "--help"],
    "mrrt table1 --help": [sys.executable, "-m", "robots.experiments", "table1", "--help"],
    'python -c "import torch"': [sys.executable, "-c", "import torch"],
}


def wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    times: dict[str, list[float]] = {k: [] for k in COMMANDS}
    for cmd in COMMANDS.values():
        wall(cmd)  # warm the file cache
    for _ in range(REPEATS):
        for k, cmd in COMMANDS.items():
            times[k].append(wall(cmd))
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med['python -c "import torch"']
    for k, v in times.items():
        print(f"{k:28s} median {med[k]:.3f} s (min {min(v):.3f}, max {max(v):.3f})")
    for k in ("mrrt --help", "mrrt table1 --help"):
        print(f"{k} / import torch = {med[k] / base:.2f} (target <= 0.5)")


if __name__ == "__main__":
    main()
