"""The planner registry of the experiments: a name -> a backend that runs one planning trial.

A backend takes the trial's problem, evaluator, seed and the task's setup, and returns the
planner's result. :func:`register` adds one; :func:`get` refuses an unknown name (a typo never
silently runs another planner).
"""

from __future__ import annotations

from collections.abc import Callable

import torchmanifold
from planners import RRT, ManifoldRRT, ManifoldRRTConfig, RRTConfig

from ..exceptions import RobotError

Backend = Callable  # (problem, evaluator, setup, cfg, seed, cache: dict) -> PlanningResult

PLANNERS: dict[str, Backend] = {}


def register(name: str) -> Callable[[Backend], Backend]:
    """Decorator: register a backend under ``name`` (an existing name is an error)."""

    def deco(fn: Backend) -> Backend:
        if name in PLANNERS:
            raise RobotError(f"planner {name!r} is already registered")
        PLANNERS[name] = fn
        return fn

    return deco


def get(name: str) -> Backend:
    """The backend registered as ``name``.

    Raises:
        RobotError: no planner of that name.
    """
    try:
        return PLANNERS[name]
    except KeyError:
        raise RobotError(f"unknown planner {name!r}; choose among {sorted(PLANNERS)}") from None


@register("cRRT")
def crrt(problem, evaluator, setup, cfg, seed: int, cache: dict):
    """RRT in configuration space with the experiment's norm (``cfg.crrt_norm``)."""
    rc = RRTConfig(
        step_size=setup.step_size,
        goal_bias=cfg.goal_bias,
        max_iterations=cfg.max_iterations,
        norm=cfg.crrt_norm,
        seed=seed,
    )
    return RRT(problem, evaluator, rc).solve()


@register("mRRT")
def mrrt(problem, evaluator, setup, cfg, seed: int, cache: dict):
    """mRRT on the task's learned manifold (the checkpoint is loaded once per process)."""
    if setup.checkpoint not in cache:
        cache[setup.checkpoint] = torchmanifold.load(setup.checkpoint)
    mc = ManifoldRRTConfig(
        step_size=setup.step_size,
        goal_bias=cfg.goal_bias,
        max_iterations=cfg.max_iterations,
        seed=seed,
        manifold_tolerance=cfg.manifold_tolerance,
    )
    return ManifoldRRT(problem, evaluator, cache[setup.checkpoint], mc).solve()


__all__ = ["PLANNERS", "Backend", "register", "get"]
