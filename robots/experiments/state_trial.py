"""The stateful planners (``cRRT-state``, ``mRRT-state``: :mod:`robots.experiments.phase`) as
trials of the experiments (Table 1, goals, sweeps): the registry's planner functions, the
phase manifold's training in the parent process, and the record fields of a stateful trial.

A stateful trial plans the same query as the quasi-static planners of its task: from the
setup's start (the robot at rest, placed on its foot) to the setup's goal configuration,
within the same tolerance (``tolerance_steps`` x ``step_scale`` x the task's dx), arrived at
in the task's end support. The state planners add what their goal means in physics: a reached
vertex must come to rest after the hold (:class:`robots.sim.state_goals.ConfigurationStateGoal`).
Their evaluator is the task's robot's stateful one (the driver's ``stateful_evaluator``, with
the quasi-static evaluator's thresholds); a robot without one cannot take them
(:func:`check_task` says so before any work). Their step is the phase task's (the
demonstrations' mean displacement per segment x 1.3, times ``step_scale``), their budgets and
goal bias the settings'; ``crrt_norm``, ``manifold_tolerance`` and ``sampling`` are the
quasi-static planners' and unused here.

Nothing here keeps module state: what a worker loads once (the stateful evaluator, the phase
task and its manifold) lives in the worker's ``models`` cache.
"""

from __future__ import annotations

import time
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from ..exceptions import RobotError
from ..registry import registry

STATE_PLANNERS = ("cRRT-state", "mRRT-state")
"""The stateful planners' registered names (:data:`robots.experiments.phase.STATE_PLANNERS`)."""


def is_state_planner(name: str) -> bool:
    """Whether ``name`` is one of :data:`STATE_PLANNERS`."""
    return name in STATE_PLANNERS


def check_task(planner: str, robot: str | None, task: str) -> None:
    """Refuse a stateful planner for a task whose robot has no stateful evaluator (cheap).

    Raises:
        RobotError: naming the planner, the task and the robot.
    """
    drv = registry().driver(robot)
    if not callable(getattr(drv, "stateful_evaluator", None)):
        raise RobotError(
            f"planner {planner!r} plans in phase space on a stateful physics evaluator, but "
            f"task {task!r}: robot {drv.name!r} has none (its driver has no "
            "stateful_evaluator); use a quasi-static planner for this task"
        )


def _lsml(checkpoint: str):
    """The :class:`torchmanifold.LSMLConfig` a cached checkpoint was trained with (its
    metadata, :mod:`robots.experiments.cache`), so that the phase manifold is trained alike."""
    import torchmanifold
    from torchmanifold import LSMLConfig

    extra = torchmanifold.read_metadata(checkpoint).get("extra") or {}
    d = extra.get("lsml")
    if not isinstance(d, dict):
        raise RobotError(f"checkpoint {checkpoint!r} does not name its LSML settings")
    known = {f.name for f in fields(LSMLConfig)}
    return LSMLConfig(**{k: tuple(v) if isinstance(v, list) else v
                         for k, v in d.items() if k in known})  # fmt: skip


def _task_source(setup):
    if setup.source is None:
        raise RobotError(
            f"task {setup.task!r} was built in memory: a stateful trial reloads its "
            "demonstrations in the worker, so give the task as a file or a shipped name"
        )
    return setup.source


def prepare(setup, robot) -> None:
    """Train (or load) the phase manifold of a task's setup into the setup's model cache: run
    in the parent before the trials, so that workers only load it."""
    from . import phase

    drv = registry().driver(setup.robot)
    rollout = drv.stateful_evaluator(robot, setup.task)
    phase.prepare_phase_task(_task_source(setup), Path(setup.checkpoint).parent, robot,
                             rollout.segment_time, lsml=_lsml(setup.checkpoint),
                             trajectories=setup.trajectories)  # fmt: skip


def parts(setup, evaluator, models: dict):
    """(stateful rollout, phase task) of a setup, loaded once into ``models``: the rollout on
    the quasi-static ``evaluator``'s robot and thresholds (its ``robot`` and ``config``; the
    driver's defaults where it has none)."""
    from . import phase

    key = ("stateful trial", setup.robot, setup.task, setup.checkpoint, setup.trajectories,
           id(evaluator))  # fmt: skip
    if key not in models:
        drv = registry().driver(setup.robot)
        robot = getattr(evaluator, "robot", None) or drv.load()
        rollout = drv.stateful_evaluator(robot, setup.task, getattr(evaluator, "config", None))
        task = phase.prepare_phase_task(_task_source(setup), Path(setup.checkpoint).parent,
                                        robot, rollout.segment_time,
                                        lsml=_lsml(setup.checkpoint),
                                        trajectories=setup.trajectories)  # fmt: skip
        models[key] = (evaluator, rollout, task)  # the evaluator kept: its id stays unique
    return models[key][1:]


def plan(name: str, problem, evaluator, setup, settings, seed: int, models: dict):
    """One stateful planning run of ``problem`` (its start, goal configuration and tolerance,
    box) as :func:`robots.experiments.phase.state_planner` builds the planner; returns its
    :class:`~planners.state_tree.StatePlanResult`."""
    from . import phase

    rollout, task = parts(setup, evaluator, models)
    goal_q = np.asarray(problem.goal.q, dtype=np.float64)
    same = goal_q.shape == task.goal.shape and np.array_equal(goal_q, task.goal)
    query = replace(
        task,
        start=problem.start.numpy().astype(np.float64),
        goal=goal_q,
        goal_velocity=task.goal_velocity if same else np.zeros_like(goal_q),
        lower=problem.lower.numpy().astype(np.float64),
        upper=problem.upper.numpy().astype(np.float64),
        step_size=settings.step_scale * task.step_size,
        tolerance=float(problem.goal.tolerance),
        end_support=setup.end_support,
    )
    goal = phase.configuration_goal(query, rollout)
    planner = phase.state_planner(name, query, rollout, goal, seed,
                                  max_iterations=settings.max_iterations,
                                  goal_bias=settings.goal_bias, models=models,
                                  max_time_s=settings.max_time_s,
                                  backend=settings.backend)  # fmt: skip
    return planner.solve()


def record_fields(result, setup, evaluator, models: dict, settings) -> dict:
    """A stateful trial's own record fields: ``step_size`` (the state planners' step [rad]),
    ``segment_time_s``, ``motion_duration_s`` (segments x segment time; None without a path),
    ``replay_exact`` (the path's commands replayed as one continuous simulation from its root
    reproduce every stored vertex state bit for bit; None without a path) and ``goal_reason``."""
    rollout, task = parts(setup, evaluator, models)
    exact = None
    if result.success and result.segments:
        replayed = rollout.replay(result.states[0], result.segments)
        exact = all(np.array_equal(a, b)
                    for a, b in zip(replayed, result.states[1:], strict=True))  # fmt: skip
    elif result.success:
        exact = True  # the start was the goal: nothing to replay
    return {
        "step_size": settings.step_scale * task.step_size,
        "segment_time_s": float(result.segment_time),
        "motion_duration_s": result.motion_duration if result.success else None,
        "replay_exact": exact,
        "goal_reason": result.goal_reason,
    }


def execution_fields(result, rec: dict, setup, robot, evaluator, models: dict, goal_q,
                     target) -> dict:  # fmt: skip
    """The execution fields of a stateful trial (those a quasi-static trial's execution
    writes): the plan *is* the motion, so it ``executable`` when it was found, its replay is
    exact (``rec["replay_exact"]``) and its last vertex's hold passed (the goal's verdict);
    ``end_support`` and ``task_error_mm`` (the task frame's position, e.g. the swing sole in
    the stance frame, against where the goal configuration puts it [mm]) are those at the end
    of that hold, run again from the path's last state."""
    if not result.success:
        return {"executable": False, "exec_reason": "no path", "exec_failed_segment": None,
                "task_error_mm": None, "end_support": None, "execution_time_s": 0.0}  # fmt: skip
    t0 = time.perf_counter()
    rollout, _ = parts(setup, evaluator, models)
    drv = registry().driver(setup.robot)
    if target is None:
        target = drv.task_point(robot, goal_q, setup.stance)
    target = np.asarray(target, dtype=np.float64)
    if target.shape != (3,) or not np.isfinite(target).all():
        raise RobotError(f"target must be a finite (3,) position [m]; got {target!r}")
    held = rollout.hold(result.states[-1])
    q_end = rollout.configuration(held.state)
    err = float(np.linalg.norm(np.asarray(drv.task_point(robot, q_end, setup.stance)) - target))
    exact = bool(rec.get("replay_exact"))
    return {
        "executable": exact and held.valid,
        "exec_reason": "ok" if exact and held.valid else (
            f"hold: {held.reason}" if exact else "the replay differs from the plan"),
        "exec_failed_segment": None,
        "task_error_mm": 1e3 * err,
        "end_support": str(held.support),
        "execution_time_s": time.perf_counter() - t0,
    }


__all__ = [
    "STATE_PLANNERS",
    "is_state_planner",
    "check_task",
    "prepare",
    "parts",
    "plan",
    "record_fields",
    "execution_fields",
]
