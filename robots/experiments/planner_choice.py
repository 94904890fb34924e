"""Which planners an experiment compares, and the baseline of its ratios.

Table 1, goals and sweep all take a list of planner names (registered in
:mod:`robots.experiments.planner_registry`) and a baseline among them: columns, rows and plot
lines follow the list's order, and every ratio is a planner's value over the baseline's. This
module loads no planner (the CLI's parser imports it); the names are checked against the
registry only by :func:`check_planners`.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..exceptions import RobotError

DEFAULT_PLANNERS: tuple[str, ...] = ("cRRT", "mRRT")
"""The planners every experiment compares by default (the paper's two), cRRT the baseline."""


def check_planners(
    planners: Sequence[str], baseline: str | None = None, error: type[Exception] = RobotError
) -> tuple[tuple[str, ...], str]:
    """The planners as a tuple and the baseline (default: the first planner), checked.

    Args:
        planners: registered planner names, at least one, none repeated.
        baseline: the planner the ratios are taken against; must be one of ``planners``.
        error: the exception class raised (an experiment's own error type).

    Raises:
        error: no planner, a repeated or unknown name, or a baseline not among the planners,
            naming the bad value.
    """
    from .planner_registry import PLANNERS

    if isinstance(planners, str) or not isinstance(planners, Sequence):
        raise error(f"planners must be a list of names; got {planners!r}")
    names = tuple(planners)
    if not names:
        raise error("planners must name at least one planner")
    for p in names:
        if not isinstance(p, str) or p not in PLANNERS:
            raise error(f"unknown planner {p!r}; choose among {sorted(PLANNERS)}")
        if names.count(p) > 1:
            raise error(f"planner {p!r} is given twice")
    base = names[0] if baseline is None else baseline
    if base not in names:
        raise error(f"baseline {base!r} is not among the planners {list(names)}")
    return names, base


def check_records_planners(records, planners: Sequence[str], what: str = "the report") -> None:
    """Refuse records of a planner that ``planners`` does not list: its trials would run and
    then be missing from every table without a word.

    Raises:
        RobotError: naming the planners left out.
    """
    extra = sorted({r["planner"] for r in records} - set(planners))
    if extra:
        raise RobotError(
            f"{what} lists the planners {list(planners)} but the records hold trials of "
            f"{extra}; give every planner (their trials would be missing from the tables)"
        )


__all__ = ["DEFAULT_PLANNERS", "check_planners", "check_records_planners"]
