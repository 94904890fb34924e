"""`mrrt table1` (also `mrrt-table1`): the paper's Table 1."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import cli_common as cc
from .base import Parser, UsageError, load_demos


def _task_source(text: str) -> str:
    """A --tasks entry: a shipped task's name (any registered robot's) or a demonstration
    file's path."""
    from ...registry import registry

    MOTIONS = registry().shipped_tasks()
    if text in MOTIONS:
        return text
    p = Path(text)
    if p.is_file():
        return text
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; expected a demonstration file")
    raise argparse.ArgumentTypeError(
        f"unknown task {text!r}: neither a shipped task ({', '.join(sorted(MOTIONS))}) nor a file"
    )


def _add_table1_arguments(p: argparse.ArgumentParser) -> None:
    from ...demonstrations.names import PAPER_TASKS
    from ...registry import registry

    reg = registry()
    shipped = reg.shipped_tasks()  # {task: robot}
    with_paper = [t for t in sorted(shipped) if t in PAPER_TASKS]
    without = [t for t in sorted(shipped) if t not in with_paper and shipped[t] == reg.default]
    others = {r: [t for t in sorted(shipped) if shipped[t] == r] for r in reg.names}
    on_others = "; ".join(f"{r}: {', '.join(ts)}" for r, ts in others.items()
                          if ts and r != reg.default)  # fmt: skip
    p.add_argument(
        "--quick", action="store_true", help="a quick look: 2 trials, 800 iterations per run"
    )
    p.add_argument(
        "--trials", type=cc.positive_int, help="trials per task and planner (default 10)"
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        type=_task_source,
        metavar="TASK",
        help=f"shipped tasks ({', '.join(with_paper)} with the paper's values; "
        f"{', '.join(without)} without; other robots' tasks, {on_others}; each planned on "
        "its robot) or demonstration files (default step kick backstep)",
    )
    cc.add_planner_arguments(p)
    from ..planner_settings import PlannerSettings

    p.add_argument(
        "--max-iterations",
        type=cc.positive_int,
        help=f"iteration budget per planning run (default {PlannerSettings.max_iterations})",
    )
    p.add_argument(
        "--seed", type=cc.seed, help="trial i uses planner seed SEED + i (default 0)"
    )
    p.add_argument(
        "--out",
        type=cc.results_dir,
        default=Path("results/table1"),
        help="results folder: new, empty, or an earlier result set (default results/table1)",
    )
    p.add_argument("--no-render", action="store_true", help="skip the filmstrips and GIFs")
    cc.add_runner_arguments(p)


def _table1_check(args) -> None:
    from ...exceptions import RobotError

    if args.address is not None and args.runner != "ray":
        raise UsageError("--address needs --runner ray")
    if args.runner == "ray":
        from ...runner import BackendUnavailableError, import_ray

        try:
            import_ray()
        except BackendUnavailableError as e:
            raise UsageError(str(e)) from None
    tasks = args.tasks or []
    dup = sorted({t for t in tasks if tasks.count(t) > 1})
    if dup:
        raise UsageError(f"--tasks names {dup} more than once")
    robots = [load_demos(t).robot for t in tasks]  # a damaged or foreign file: a bad argument
    from ..state_trial import check_task, is_state_planner

    for p in args.planners or ():  # e.g. a stateful planner on a robot without physics state
        if is_state_planner(p):
            for t, robot in zip(tasks, robots, strict=True):
                try:
                    check_task(p, robot, t)
                except RobotError as e:
                    raise UsageError(str(e)) from None


def parse(argv: list[str] | None = None):
    """The :class:`ExperimentConfig` of ``mrrt table1`` arguments (kept for callers of the old
    ``mrrt-table1`` parser)."""
    p = Parser(prog="mrrt table1")
    _add_table1_arguments(p)
    args = p.parse_args(argv)
    return _table1_config(args)


def _table1_config(args):
    from ..config import ExperimentConfig

    kw = {"workers": args.workers, "out": args.out, "render": not args.no_render}
    if args.seed is not None:
        kw["seed"] = args.seed
    if args.quick:
        kw.update(trials=2, max_iterations=800)
    if args.trials is not None:
        kw["trials"] = args.trials
    if args.max_iterations is not None:
        kw["max_iterations"] = args.max_iterations
    if args.tasks:
        kw["tasks"] = tuple(args.tasks)
    if args.planners:
        kw["planners"] = tuple(args.planners)
    if args.baseline is not None:
        kw["baseline"] = args.baseline
    return ExperimentConfig(**kw)


def _table1(args) -> int:
    _table1_check(args)  # before torch and MuJoCo load
    from ...exceptions import RobotError
    from ...runner import OutputDirError, RunInterrupted, RunnerConfig
    from ..table1 import run

    try:
        cfg = _table1_config(args)
        runner = RunnerConfig(backend=args.runner, workers=args.workers, address=args.address)
    except RobotError as e:
        raise UsageError(str(e)) from None
    print(
        f"Table 1: tasks {', '.join(cfg.tasks)}; {cfg.trials} trials; {args.workers} "
        f"{'Ray actors' if args.runner == 'ray' else 'workers'} -> {cfg.out}"
    )
    try:
        results = run(cfg, runner=runner, resume=args.resume)
    except OutputDirError as e:  # raised before any training
        raise UsageError(str(e)) from None
    except RunInterrupted as e:
        print(f"mrrt table1: {e}; run again with --resume to finish", file=sys.stderr)
        return e.exit_code
    print((Path(cfg.out) / "table1.md").read_text())
    from ..report import numerics_line

    print(numerics_line(results))
    print(f"done in {results['total_time_s'] / 60:.1f} min; report: {results['report']}")
    if results["n_failed"]:
        print(f"mrrt table1: {results['n_failed']} trials failed (named in the report)",
              file=sys.stderr)  # fmt: skip
        return 1
    return 0


def register(sub) -> list:
    """Add the subcommand to ``sub``; returns its leaf parsers."""
    t = sub.add_parser(
        "table1",
        help="reproduce the paper's Table 1 (cRRT vs mRRT)",
        description="Reproduce Table 1 of Havoutis & Ramamoorthy: cRRT vs mRRT, each task planned on the robot its demonstrations name (robots/data/robots.toml).",
    )
    _add_table1_arguments(t)
    t.set_defaults(handler=_table1)
    return [t]
