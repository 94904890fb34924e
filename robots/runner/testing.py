"""A tiny seeded worker and a command line around it, for the runner's tests and as an example.

``python -m robots.runner.testing --records R.jsonl --jobs 20 --workers 2`` runs a toy sweep;
``--resume``, ``--backend ray`` and ``--out`` (a result set) as in a real experiment.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

from .errors import RunInterrupted
from .jobs import Job, RunnerConfig, Worker
from .run import run_jobs


class SeededWorker(Worker):
    """Sums seeded normal draws; params: ``seed``, ``n``, and faults for the tests.

    Fault params: ``sleep`` [s] before returning; ``raise`` (an exception); ``exit`` (the
    process exits with ``os._exit(3)``); ``exit_once_marker`` (a path: exit only if the file
    does not exist yet, creating it first, so the retry succeeds); ``threads`` (sets torch's
    thread count, to test that in-process runs restore it).
    """

    def setup(self, context):
        self.context = context or {}
        self.scale = float(self.context.get("scale", 1.0))
        self.pid = os.getpid()

    def run(self, job: Job) -> dict:
        p = job.params
        t0 = time.perf_counter()
        if "threads" in p:
            import torch

            torch.set_num_threads(int(p["threads"]))
        marker = p.get("exit_once_marker")
        if marker and not os.path.exists(marker):
            Path(marker).touch()
            os._exit(3)
        if p.get("exit"):
            os._exit(3)
        if p.get("raise"):
            raise ValueError(f"job {job.id} was told to raise")
        rng = np.random.default_rng(int(p.get("seed", 0)))
        x = rng.standard_normal(int(p.get("n", 100))) * self.scale
        if p.get("sleep"):
            time.sleep(float(p["sleep"]))
        return {
            "sum": float(x.sum()),
            "max": float(x.max()),
            "first": [float(v) for v in x[:3]],
            "nested": {"norm": float(np.linalg.norm(x)), "solve_time_s": time.perf_counter() - t0},
            "run_time_s": time.perf_counter() - t0,
        }


def toy_jobs(n: int, sleep: float = 0.0) -> list[Job]:
    return [Job(f"toy-{i:03d}", {"seed": 1000 + i, "n": 50 + i, "sleep": sleep}) for i in range(n)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--records", required=True)
    ap.add_argument("--jobs", type=int, default=10)
    ap.add_argument("--sleep", type=float, default=0.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--backend", default="local")
    ap.add_argument("--address", default=None)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--isolate", action="store_true")
    args = ap.parse_args(argv)
    cfg = RunnerConfig(
        backend=args.backend, workers=args.workers, address=args.address,
        records_path=args.records,
        resume=args.resume, progress=False, isolate=args.isolate,
    )  # fmt: skip
    # by its module's name, not as __main__.SeededWorker, so that Ray actors can import it
    from robots.runner.testing import SeededWorker as worker

    try:
        summary = run_jobs(toy_jobs(args.jobs, args.sleep), worker, cfg)
    except RunInterrupted as e:
        print(e, file=sys.stderr)
        return e.exit_code
    print(f"ok={summary.n_ok} failed={summary.n_failed} resumed={summary.n_resumed}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
