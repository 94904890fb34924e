"""Composable termination conditions of a solve (OMPL's PlannerTerminationCondition).

A condition looks at a run's :class:`Progress` and says whether the run must stop, and with
which :class:`~planners.PlanStatus`. ``a | b`` stops when either does (the first that does
names the status), ``a & b`` when both do (the status of the last). A planner checks its
condition once per iteration, before the iteration; a solve also stops as soon as it finds a
path (these are single-query planners).
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass

from .config import RRTConfig
from .exceptions import InvalidConfigError
from .result import PlanStatus


@dataclass
class Progress:
    """Where a run stands: the counters a condition may look at.

    Attributes:
        iterations: loop iterations run.
        n_samples: evaluated expansions.
        tree_size: vertices in the tree(s).
        started: ``time.perf_counter()`` at the start of the solve [s].
        solved: whether a path was found.
    """

    iterations: int = 0
    n_samples: int = 0
    tree_size: int = 1
    started: float = 0.0
    solved: bool = False


class Termination(ABC):
    """A condition that ends a run."""

    @abstractmethod
    def check(self, progress: Progress) -> PlanStatus | None:
        """The status to stop with, or None to go on."""

    def __or__(self, other: Termination) -> Termination:
        return AnyOf(self, other)

    def __and__(self, other: Termination) -> Termination:
        return AllOf(self, other)


def _count(name: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise InvalidConfigError(f"{name} must be an integer >= 1; got {v!r}")
    return v


class IterationLimit(Termination):
    """Stop after ``n`` iterations (status ``iteration_limit``)."""

    def __init__(self, n: int) -> None:
        self.n = _count("iteration limit", n)

    def check(self, progress):
        return PlanStatus.ITERATION_LIMIT if progress.iterations >= self.n else None


class SampleLimit(Termination):
    """Stop once ``n`` expansions were evaluated (status ``sample_limit``)."""

    def __init__(self, n: int) -> None:
        self.n = _count("sample limit", n)

    def check(self, progress):
        return PlanStatus.SAMPLE_LIMIT if progress.n_samples >= self.n else None


class TimeLimit(Termination):
    """Stop once ``seconds`` of wall time have passed since the solve began (status
    ``time_limit``, the timeout)."""

    def __init__(self, seconds: float) -> None:
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not seconds > 0:
            raise InvalidConfigError(f"time limit must be a number > 0 [s]; got {seconds!r}")
        self.seconds = float(seconds)

    def check(self, progress):
        late = time.perf_counter() - progress.started > self.seconds
        return PlanStatus.TIME_LIMIT if late else None


class SolutionFound(Termination):
    """Stop once a path was found (status ``success``)."""

    def check(self, progress):
        return PlanStatus.SUCCESS if progress.solved else None


class AnyOf(Termination):
    """Stop when any of the conditions does; the first that does names the status."""

    def __init__(self, *conditions: Termination) -> None:
        self.conditions = _flatten(AnyOf, conditions)

    def check(self, progress):
        for c in self.conditions:
            s = c.check(progress)
            if s is not None:
                return s
        return None


class AllOf(Termination):
    """Stop when all of the conditions do; the last names the status."""

    def __init__(self, *conditions: Termination) -> None:
        self.conditions = _flatten(AllOf, conditions)

    def check(self, progress):
        s = None
        for c in self.conditions:
            s = c.check(progress)
            if s is None:
                return None
        return s


def _flatten(kind, conditions) -> tuple[Termination, ...]:
    out: list[Termination] = []
    for c in conditions:
        if not isinstance(c, Termination):
            raise InvalidConfigError(f"a termination condition is needed; got {type(c).__name__}")
        out.extend(c.conditions if isinstance(c, kind) else (c,))
    return tuple(out)


def from_config(config: RRTConfig) -> Termination:
    """The budgets of a config as one condition, checked in the order the planners always
    checked them: iterations, then samples, then time."""
    cond: Termination = IterationLimit(config.max_iterations)
    if config.max_samples is not None:
        cond = cond | SampleLimit(config.max_samples)
    if config.max_time_s is not None:
        cond = cond | TimeLimit(config.max_time_s)
    return cond
