"""`mrrt-table1` / `python -m robots.experiments`: reproduce the paper's Table 1."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from .config import ExperimentConfig


def parse(argv: list[str] | None = None) -> ExperimentConfig:
    p = argparse.ArgumentParser(
        prog="mrrt-table1",
        description="Reproduce Table 1 of Havoutis & Ramamoorthy: cRRT vs mRRT on the KHR-2HV.",
    )
    p.add_argument(
        "--quick", action="store_true", help="a quick look: 2 trials, 800 iterations per run"
    )
    p.add_argument("--trials", type=int, help="trials per task and planner (default 10)")
    p.add_argument(
        "--tasks", nargs="+", choices=("step", "kick", "backstep"), help="tasks (default all three)"
    )
    p.add_argument(
        "--max-iterations", type=int, help="iteration budget per planning run (default 3000)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="parallel processes (default 2)",
    )
    p.add_argument("--seed", type=int, default=0, help="trial i uses planner seed SEED + i")
    p.add_argument("--out", type=Path, default=Path("results/table1"), help="results folder")
    p.add_argument("--no-render", action="store_true", help="skip the filmstrips")
    a = p.parse_args(argv)
    kw = {"workers": a.workers, "seed": a.seed, "out": a.out, "render": not a.no_render}
    if a.quick:
        kw.update(trials=2, max_iterations=800)
    if a.trials is not None:
        kw["trials"] = a.trials
    if a.max_iterations is not None:
        kw["max_iterations"] = a.max_iterations
    if a.tasks:
        kw["tasks"] = tuple(a.tasks)
    return ExperimentConfig(**kw)


def main(argv: list[str] | None = None) -> None:
    from .report import write
    from .table1 import run

    cfg = parse(argv)
    print(
        f"Table 1: tasks {', '.join(cfg.tasks)}; {cfg.trials} trials; {cfg.workers} workers -> {cfg.out}"
    )
    results = run(cfg)
    report = write(results, cfg)
    print((Path(cfg.out) / "table1.md").read_text())
    print(f"done in {results['total_time_s'] / 60:.1f} min; report: {report}")
