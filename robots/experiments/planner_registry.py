"""The planner registry of the experiments: a name -> the function that runs one planning trial.

A planner function takes the trial's problem, evaluator, the task's setup
(:class:`~robots.experiments.trial.TaskSetup`), the planner settings
(:class:`~robots.experiments.trial.PlannerSettings`), the seed and a model cache
{checkpoint: model}, and returns the planner's :class:`~planners.PlanResult`.
:func:`get` refuses an unknown name (a typo never silently runs another planner). The
registry is read-only: trials run in worker processes (or Ray actors) that import this module
afresh, so a planner added at run time in the parent would silently be missing there; a new
planner is a function here and an entry in :data:`PLANNERS`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from types import MappingProxyType

import torchmanifold
from planners import (
    RRT,
    ManifoldRRT,
    ManifoldRRTConfig,
    ManifoldRRTConnect,
    RRTConfig,
    RRTConnect,
)

from ..exceptions import RobotError
from ..registry import registry
from .state_trial import STATE_PLANNERS, is_state_planner
from .state_trial import check_task as check_state_task
from .state_trial import plan as plan_state

PlannerFunction = Callable
"""(problem, evaluator, setup, settings, seed, models: dict) -> PlanResult."""


def get(name: str) -> PlannerFunction:
    """The planner function registered as ``name``.

    Raises:
        RobotError: no planner of that name.
    """
    try:
        return PLANNERS[name]
    except KeyError:
        raise RobotError(f"unknown planner {name!r}; choose among {sorted(PLANNERS)}") from None


def _crrt_config(setup, settings, seed: int) -> RRTConfig:
    return RRTConfig(
        step_size=settings.step_scale * setup.step_size,
        goal_bias=settings.goal_bias,
        max_iterations=settings.max_iterations,
        norm=settings.crrt_norm,
        seed=seed,
        max_time_s=settings.max_time_s,
    )


def crrt(problem, evaluator, setup, settings, seed: int, models: dict):
    """RRT in configuration space with the settings' norm (``settings.crrt_norm``)."""
    return RRT(problem, evaluator, _crrt_config(setup, settings, seed)).solve()


def crrt_connect(problem, evaluator, setup, settings, seed: int, models: dict):
    """RRT-Connect in cRRT's space (the settings of :func:`crrt`; goal bias unused)."""
    return RRTConnect(problem, evaluator, _crrt_config(setup, settings, seed)).solve()


def _mrrt_parts(setup, settings, seed: int, models: dict):
    """The task's model (each checkpoint is loaded once into ``models``) and mRRT's config."""
    if setup.checkpoint not in models:
        models[setup.checkpoint] = torchmanifold.load(setup.checkpoint)
    mc = ManifoldRRTConfig(
        step_size=settings.step_scale * setup.step_size,
        goal_bias=settings.goal_bias,
        max_iterations=settings.max_iterations,
        seed=seed,
        max_time_s=settings.max_time_s,
        manifold_tolerance=settings.manifold_tolerance,
        backend=settings.backend,  # mRRT's compute path (ManifoldRRTConfig's name)
        sampling=settings.sampling,
    )
    return models[setup.checkpoint], mc


def mrrt(problem, evaluator, setup, settings, seed: int, models: dict):
    """mRRT on the task's learned manifold (each checkpoint is loaded once into ``models``)."""
    model, mc = _mrrt_parts(setup, settings, seed, models)
    return ManifoldRRT(problem, evaluator, model, mc).solve()


def mrrt_connect(problem, evaluator, setup, settings, seed: int, models: dict):
    """RRT-Connect on the task's learned manifold (the settings of :func:`mrrt`; goal bias
    unused)."""
    model, mc = _mrrt_parts(setup, settings, seed, models)
    return ManifoldRRTConnect(problem, evaluator, model, mc).solve()


def _ompl_config(setup, settings, seed: int):
    """OMPL's settings from cRRT's: step, goal bias, budgets and seed."""
    from planners.ompl import OMPLConfig

    return OMPLConfig(
        step_size=settings.step_scale * setup.step_size,
        goal_bias=settings.goal_bias,
        max_iterations=settings.max_iterations,
        seed=seed,
        max_time_s=settings.max_time_s,
    )


def ompl(name: str, problem, evaluator, setup, settings, seed: int, models: dict):
    """OMPL's planner ``name`` (``planners.ompl``; the [ompl] extra, else a clear error) with
    cRRT's step, goal bias, budgets and seed, in the weighted Euclidean metric (cRRT's norm 2)."""
    from planners.ompl import make_planner

    return make_planner(name, problem, evaluator, _ompl_config(setup, settings, seed)).solve()


ANALYTIC_PLANNERS = MappingProxyType(
    {
        "OMPL-Projected-RRT": "ompl-projected-rrt",
        "OMPL-Projected-RRTConnect": "ompl-projected-rrtconnect",
    }
)
"""The planners that plan on the task's analytic constraint (OMPL's ProjectedStateSpace), by
name -> their ``planners.ompl`` name: they need one from the task's robot's driver."""


def check_task(planner: str, robot: str | None, task: str) -> None:
    """Refuse a planner for a task it cannot plan (cheap: before any training or trial).

    Args:
        planner: a registered planner name.
        robot: the task's robot (registry name; None: the default robot).
        task: the task's name.

    Raises:
        RobotError: an analytic-constraint planner on a task whose robot has no analytic
            constraint for it, or a stateful planner on a task whose robot has no stateful
            evaluator, naming the planner, the task and the robot.
    """
    if planner in ANALYTIC_PLANNERS:
        _analytic_constraint(planner, robot, task, {})
    if is_state_planner(planner):
        check_state_task(planner, robot, task)


def _analytic_constraint(planner: str, robot: str | None, task: str, models: dict):
    """The task's analytic constraint from its robot's driver, kept in ``models`` (one per
    worker: it holds its own MuJoCo data, and a trial's projections run one at a time)."""
    key = ("analytic constraint", robot, task)
    if key not in models:
        drv = registry().driver(robot)
        c = drv.analytic_constraint(drv.load(), task)
        if c is None:
            raise RobotError(
                f"planner {planner!r} plans on the task's analytic constraint, but task "
                f"{task!r}: robot {drv.name!r} has no analytic constraint for it"
            )
        models[key] = c
    return models[key]


def ompl_projected(name: str, problem, evaluator, setup, settings, seed: int, models: dict):
    """OMPL's projected planner ``name`` (ProjectedStateSpace) on the task's analytic
    constraint (its robot's driver: :meth:`~robots.registry.RobotDriver.analytic_constraint`),
    with cRRT's step, goal bias, budgets and seed: the true constraint as the anchor that the
    learned manifold is measured against.

    Raises:
        RobotError: the task's robot has no analytic constraint for it.
    """
    from planners.ompl import make_planner

    display = next(k for k, v in ANALYTIC_PLANNERS.items() if v == name)
    constraint = _analytic_constraint(display, setup.robot, setup.task, models)
    cfg = _ompl_config(setup, settings, seed)
    return make_planner(name, problem, evaluator, cfg, constraint=constraint).solve()


PLANNERS = MappingProxyType(
    {"cRRT": crrt, "mRRT": mrrt, "cRRT-Connect": crrt_connect, "mRRT-Connect": mrrt_connect}
    | {
        display: partial(ompl, name)
        for name, display in (
            ("ompl-rrt", "OMPL-RRT"),
            ("ompl-rrtconnect", "OMPL-RRTConnect"),
            ("ompl-kpiece1", "OMPL-KPIECE1"),
            ("ompl-bitrrt", "OMPL-BiTRRT"),
        )
    }
    | {display: partial(ompl_projected, name) for display, name in ANALYTIC_PLANNERS.items()}
    | {name: partial(plan_state, name) for name in STATE_PLANNERS}
)
"""The planners of the experiments, by name (read-only)."""

__all__ = ["PLANNERS", "ANALYTIC_PLANNERS", "STATE_PLANNERS", "PlannerFunction", "get",
           "check_task"]
