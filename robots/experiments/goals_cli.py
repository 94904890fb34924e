"""`mrrt goals`: plan the chosen planners (default cRRT and mRRT) to held-out task-space
targets of each task's demonstration family, execute the paths and measure the physical foot
error.

The experiment itself (the held-out design, the goal solver, the outputs) is described in
:mod:`robots.experiments.goals`; this module holds its command line, which loads neither torch
nor MuJoCo, so that ``mrrt goals --help`` and a bad argument answer at once.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from ..demonstrations.names import PAPER_TASKS
from ..exceptions import RobotError
from . import cli_common

TASKS = PAPER_TASKS

HOLDOUT: dict[str, tuple[float, ...]] = {
    "step": (0.015, 0.025, 0.04, 0.05),
    "kick": (0.0, 0.03, 0.06, 0.09),
    "backstep": (0.015, 0.025, 0.04, 0.05),
}
"""Held-out parameter values per task (commanded sole offsets [m], members of the family)."""

QUICK_HOLDOUT: dict[str, tuple[float, ...]] = {
    "step": (0.025, 0.05),
    "kick": (0.03, 0.09),
    "backstep": (0.04, 0.05),
}
"""``--quick``: one interpolation and the upper extrapolation target per task (default ones)."""

LATERAL: tuple[float, ...] = (-0.01, 0.01)
"""Sideways offsets of the lateral targets from the nominal demonstration's end [m]."""
QUICK_LATERAL: tuple[float, ...] = (0.01,)


def family_split(task: str, held_out: Sequence[float]) -> tuple[list[int], list[tuple[int, str]]]:
    """The training indices and the held-out (index, kind) pairs of a task's family.

    Args:
        task: the task (its family: :func:`robots.demonstrations.load_family`).
        held_out: held-out parameter values; each must be a family member (to 1e-9).

    Returns:
        ``(train, held)``: the family indices trained on (ascending) and, per held-out value,
        its index and "interpolation" (strictly inside the trained range) or "extrapolation".

    Raises:
        RobotError: a value that is not in the family, a repeated value, or fewer than two
            trajectories left to train on.
    """
    from ..demonstrations.data import load_family

    values = list(load_family(task).parameters)
    held: list[int] = []
    for v in held_out:
        hits = [i for i, p in enumerate(values) if abs(p - float(v)) <= 1e-9]
        if not hits:
            raise RobotError(f"task {task!r}: {v!r} is not a family value; choose among {values}")
        if hits[0] in held:
            raise RobotError(f"task {task!r}: held-out value {v!r} is repeated")
        held.append(hits[0])
    train = [i for i in range(len(values)) if i not in held]
    if len(train) < 2:
        raise RobotError(
            f"task {task!r}: holding out {list(held_out)} leaves {len(train)} trajectories; "
            "the manifold needs at least 2"
        )
    lo, hi = min(values[i] for i in train), max(values[i] for i in train)
    return train, [(i, "interpolation" if lo < values[i] < hi else "extrapolation") for i in held]


def holdout_arg(text: str) -> tuple[str, tuple[float, ...]]:
    """``TASK=V1,V2,...``: a task's held-out family values [m] (checked against the family)."""
    task, sep, values = text.partition("=")
    if not sep or task not in TASKS:
        raise argparse.ArgumentTypeError(
            f"expected TASK=V1,V2,... with TASK in {TASKS}; got {text!r}"
        )
    try:
        vs = tuple(float(v) for v in values.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers after {task}=; got {values!r}"
        ) from None
    try:
        family_split(task, vs)
    except RobotError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return task, vs


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``mrrt goals`` flags (the runner's from :mod:`robots.experiments.cli_common`)."""
    p.add_argument(
        "--quick",
        action="store_true",
        help="a quick look: 2 trials, 1000 iterations, one interpolation and one "
        "extrapolation target per task",
    )
    p.add_argument("--tasks", nargs="+", choices=TASKS, help="tasks (default all three)")
    p.add_argument(
        "--trials",
        type=cli_common.positive_int,
        help="trials per target and planner (default 10)",
    )
    from .planner_settings import PlannerSettings

    p.add_argument(
        "--max-iterations",
        type=cli_common.positive_int,
        help="iteration budget per planning run "
        f"(default {PlannerSettings.max_iterations}; --quick 1000)",
    )
    p.add_argument(
        "--holdout",
        type=holdout_arg,
        action="append",
        metavar="TASK=V1,V2,...",
        help="held-out family values of a task [m], e.g. kick=0.045,0.09 (repeatable; default "
        + "; ".join(f"{t}={','.join(f'{v:g}' for v in vs)}" for t, vs in HOLDOUT.items())
        + ")",
    )
    p.add_argument(
        "--no-lateral",
        action="store_true",
        help="no lateral targets (default: the nominal end moved "
        + ", ".join(f"{1e3 * v:+g}" for v in LATERAL)
        + " mm sideways; --quick: +10 mm)",
    )
    p.add_argument(
        "--together",
        action="store_true",
        help="hold a task's values out of one training set (default: leave one out)",
    )
    cli_common.add_planner_arguments(p)
    p.add_argument(
        "--seed", type=cli_common.seed, help="trial i uses planner seed SEED + i (default 0)"
    )
    p.add_argument(
        "--out", type=cli_common.results_dir, default=Path("results/goals"),
        help="results folder: new, empty, or an earlier result set (default results/goals)"
    )
    cli_common.add_runner_arguments(p)


def main(args: argparse.Namespace | Sequence[str] | None = None) -> int:
    """Run ``mrrt goals`` (:func:`robots.experiments.goals.main`)."""
    from .goals import main as run_goals

    return run_goals(args)
