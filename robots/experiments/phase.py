"""Planning in phase space (the paper's closing "future work"): the velocity-augmented manifold,
the stateful planners ``cRRT-state`` / ``mRRT-state`` on a task, the dynamic kick and the
walk that travels, each judged in MuJoCo.

The velocity-augmented manifold is LSML on x = (q, tau qdot): q the demonstrated planning
joints [rad], qdot their velocities by central differences of the recorded samples at the
file's own period ``dt`` (5 ms), tau [s] the time scale :func:`velocity_scale` chooses so that
both halves spread alike (tau = sqrt(sum_j var q_j / sum_j var qdot_j) over the demonstrations):
tau qdot is in radians, the configuration change at the demonstrated speed over tau.

Nothing here keeps module state; every function takes what it uses.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

import numpy as np
import torch

import torchmanifold
from planners import lsml_space, neighbour_step_size
from planners.state_tree import StatePlanResult, StateTreeConfig, StateTreePlanner
from torchmanifold import LSMLConfig

from ..demonstrations import as_task
from ..exceptions import RobotError
from ..sim.state_goals import ConfigurationStateGoal, WorldPlacementGoal
from ..sim.state_rollout import StatefulRollout
from .cache import load_or_train

STATE_PLANNERS = ("cRRT-state", "mRRT-state")


def finite_difference_velocity(samples, dt: float) -> np.ndarray:
    """(T, D) velocities of (T, D) samples at period dt [s]: central differences inside,
    one-sided at both ends [rad/s]."""
    a = np.asarray(samples, dtype=np.float64)
    if a.ndim != 2 or len(a) < 2:
        raise RobotError(f"samples must have shape (T, D), T >= 2; got {a.shape}")
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise RobotError(f"dt must be a finite number > 0; got {dt!r}")
    return np.gradient(a, float(dt), axis=0)


def velocity_scale(trajectories, dt: float) -> float:
    """tau [s] = sqrt(sum_j var q_j / sum_j var qdot_j) over all samples of the trajectories:
    the time scale at which tau qdot spreads as much as q."""
    q = np.concatenate([np.asarray(t, dtype=np.float64) for t in trajectories])
    v = np.concatenate([finite_difference_velocity(t, dt) for t in trajectories])
    sv = float(v.var(0).sum())
    if sv <= 0:
        raise RobotError("the demonstrations do not move: no velocity scale")
    return math.sqrt(float(q.var(0).sum()) / sv)


def phase_points(trajectory, dt: float, tau: float) -> np.ndarray:
    """(T, 2D) phase points (q, tau qdot) of a (T, D) trajectory."""
    q = np.asarray(trajectory, dtype=np.float64)
    return np.concatenate([q, tau * finite_difference_velocity(q, dt)], axis=1)


@dataclass(frozen=True)
class PhaseTask:
    """What the stateful trials of a task share.

    Attributes:
        task: the task's name.
        dt: the demonstrations' sample period [s].
        duration: the first demonstration's duration [s].
        tau: the velocity scale [s].
        start, goal: (D,) first and last configuration of the first demonstration [rad].
        goal_velocity: (D,) its velocity at the end [rad/s].
        lower, upper: (D,) the sampling box [rad] (the demonstrations' box widened as the
            quasi-static trials widen it).
        velocity_box: (D,) largest demonstrated |qdot| per joint [rad/s].
        step_size: configuration step of cRRT-state [rad]: the demonstrations' mean
            displacement per segment times ``speed_up``.
        phase_step: phase step of mRRT-state: the same in phase units.
        config_checkpoint, phase_checkpoint: the two manifolds' files.
        end_support: the support phase the task ends in.
        tolerance: the goal tolerance [rad]: the quasi-static trials' (one neighbour step of
            the configuration manifold, :func:`planners.neighbour_step_size`).
    """

    task: str
    dt: float
    duration: float
    tau: float
    start: np.ndarray
    goal: np.ndarray
    goal_velocity: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_box: np.ndarray
    step_size: float
    phase_step: float
    config_checkpoint: str
    phase_checkpoint: str
    end_support: str | None
    tolerance: float


def prepare_phase_task(
    task,
    cache_dir: str | os.PathLike,
    robot,
    segment_time: float,
    *,
    lsml: LSMLConfig | None = None,
    speed_up: float = 1.3,
    bound_margin: float = 0.5,
    bound_floor: float = 0.1,
    trajectories=None,
) -> PhaseTask:
    """Train (or load) the task's configuration and phase manifolds; derive the steps.

    The steps make one segment cover ``speed_up`` times the demonstrations' mean
    displacement over one ``segment_time``: a path no longer than the demonstration in
    configuration space then moves ``speed_up`` times as fast. ``trajectories``: indices of
    the demonstrations to use (train on, take tau, steps and boxes from; the first gives the
    start, goal and duration); None: all.
    """
    from .trial import sampling_box

    if not (isinstance(speed_up, int | float) and math.isfinite(speed_up) and speed_up > 0):
        raise RobotError(f"speed_up must be a finite number > 0; got {speed_up!r}")
    t = as_task(task)
    demos = t.demonstrations
    dt = float(demos.dt)
    arrays = [np.asarray(a, dtype=np.float64) for a in demos.trajectories]
    if trajectories is not None:
        sel = [int(i) for i in trajectories]
        if not sel or len(set(sel)) != len(sel) or not all(0 <= i < len(arrays) for i in sel):
            raise RobotError(f"task {t.name!r}: trajectories must be distinct indices in "
                             f"[0, {len(arrays)}); got {list(trajectories)!r}")  # fmt: skip
        arrays = [arrays[i] for i in sel]
    for i, a in enumerate(arrays):
        robot.check(a, name=f"task {t.name!r}, trajectory {i}: sample")
    tau = velocity_scale(arrays, dt)
    phase = [phase_points(a, dt, tau) for a in arrays]
    lsml = lsml or LSMLConfig()
    trajs = [torch.tensor(a) for a in arrays]
    cmodel, _, cpath = load_or_train(cache_dir, t.name, trajs, lsml)
    _, _, ppath = load_or_train(cache_dir, f"{t.name}-phase", [torch.tensor(p) for p in phase],
                                lsml)  # fmt: skip
    per_step = np.mean([np.linalg.norm(np.diff(a, axis=0), axis=1).mean() for a in arrays])
    per_step_phase = np.mean([np.linalg.norm(np.diff(p, axis=0), axis=1).mean() for p in phase])
    n = segment_time / dt
    lower, upper = sampling_box(arrays, robot, bound_margin, bound_floor)
    vel = np.concatenate([finite_difference_velocity(a, dt) for a in arrays])
    return PhaseTask(
        task=t.name,
        dt=dt,
        duration=(len(arrays[0]) - 1) * dt,
        tau=tau,
        start=arrays[0][0].copy(),
        goal=arrays[0][-1].copy(),
        goal_velocity=finite_difference_velocity(arrays[0], dt)[-1],
        lower=lower,
        upper=upper,
        velocity_box=np.abs(vel).max(0),
        step_size=float(speed_up * per_step * n),
        phase_step=float(speed_up * per_step_phase * n),
        config_checkpoint=str(cpath),
        phase_checkpoint=str(ppath),
        end_support=t.end_support,
        tolerance=float(neighbour_step_size(cmodel, trajs)),
    )


def state_planner(
    name: str,
    setup: PhaseTask,
    rollout: StatefulRollout,
    goal,
    seed: int,
    *,
    max_iterations: int = 1500,
    goal_bias: float = 0.1,
    models: dict | None = None,
    max_time_s: float | None = None,
    backend: str = "auto",
    world: bool = False,
) -> StateTreePlanner:
    """``cRRT-state`` (box samples, configuration features, straight steps of
    ``setup.step_size``) or ``mRRT-state`` (samples on the phase manifold, phase features,
    steps of the same length projected onto it, each segment's target the stepped point
    carried on by its own demonstrated velocity over one segment; ``backend`` as
    :func:`planners.lsml_space`'s; a goal-biased step is the straight one toward the goal's
    configuration). Both try a one-segment connection to the goal from a vertex within one
    step of it. ``world`` (a goal in the world, :func:`world_goal`): mRRT-state's goal-biased
    steps start from the vertex the goal rates closest, and half of the iterations follow
    the manifold's flow from there (``flow_bias``, ``goal_nearest`` of
    :class:`~planners.state_tree.StateTreeConfig`)."""
    if name not in STATE_PLANNERS:
        raise RobotError(f"unknown stateful planner {name!r}; choose among {STATE_PLANNERS}")
    root = rollout.root_state(setup.start)
    if name == "cRRT-state":
        cfg = StateTreeConfig(
            step_size=setup.step_size,
            goal_bias=goal_bias,
            max_iterations=max_iterations,
            seed=seed,
            max_time_s=max_time_s,
            connect_radius=setup.step_size,
        )
        return StateTreePlanner(root, goal, setup.lower, setup.upper, rollout, cfg,
                                name=name)  # fmt: skip
    models = {} if models is None else models
    if setup.phase_checkpoint not in models:
        models[setup.phase_checkpoint] = torchmanifold.load(setup.phase_checkpoint)
    model = models[setup.phase_checkpoint]
    space = lsml_space(model, backend=backend)
    cfg = StateTreeConfig(
        step_size=setup.step_size,
        goal_bias=goal_bias,
        max_iterations=max_iterations,
        seed=seed,
        max_time_s=max_time_s,
        velocity_scale=setup.tau,
        velocity_box=tuple(setup.velocity_box),
        sampling="manifold",
        sampling_noise=float(model.neighbour_scale),
        connect_radius=setup.step_size,
        flow_time=rollout.segment_time,
        project_goal_steps=False,
        goal_nearest="goal" if world else "features",
        flow_bias=WORLD_FLOW_BIAS if world else 0.0,
    )
    return StateTreePlanner(root, goal, setup.lower, setup.upper, rollout, cfg, manifold=space,
                            name=name)  # fmt: skip


WORLD_FLOW_BIAS = 0.5
"""mRRT-state's flow iterations toward a world goal (measured on the walk, 10 seeds, 5000
iterations, pinned numerics, before the swing-sole steering and the re-step cost: 0.5 reached
the placement in 7, 0.3 (3000 iterations) in 5; without flow iterations none of 3 hard seeds
did. With both: 9 of 10, pinned and native; docs/phase.md)."""


def world_goal(setup: PhaseTask, rollout: StatefulRollout, robot, task=None,
               tolerance: float = 0.01, restep_cost: bool = True,
               ) -> WorldPlacementGoal:  # fmt: skip
    """The walk that travels: both soles where the task's first demonstration, played in
    physics, puts them (:func:`demonstration_placement`), each within ``tolerance`` [m], at
    rest in the task's end support. The goal bias steers a swing sole onto its placement
    (:meth:`~robots.sim.state_goals.WorldPlacementGoal.target_for`), else to the
    demonstration's last configuration. ``restep_cost``: the planner's measure of progress
    charges a sole planted off its mark a step again (the goal's ``start``: where the
    demonstration starts them); False: the plain root sum of squares of the errors."""
    from ..sim.support import Support

    feet = demonstration_placement(robot, setup.task if task is None else task)
    start = feet["start"] if restep_cost else None
    return WorldPlacementGoal(rollout, feet[Support.LEFT], feet[Support.RIGHT], setup.goal,
                              tolerance, setup.end_support or "double", start)  # fmt: skip


def configuration_goal(
    setup: PhaseTask,
    rollout: StatefulRollout,
    tolerance: float | None = None,
    max_speed: float | None = None,
):
    """The task's goal: within the quasi-static trials' tolerance of its last demonstrated
    configuration (``tolerance`` [rad] instead), at rest in its end support after a hold
    (``max_speed`` [rad/s]: also arriving no faster). A phase-space planner's goal bias aims
    at the demonstration's own arrival, (q, qdot) at its end."""
    tol = setup.tolerance if tolerance is None else tolerance
    return ConfigurationStateGoal(rollout, setup.goal, tol, setup.end_support,
                                  setup.goal_velocity, max_speed)  # fmt: skip


def demonstration_placement(robot, task) -> dict:
    """{side: (3,) world sole position} where the task's first demonstration, played in
    physics from the standing robot exactly as it was recorded, puts the soles at its end [m];
    also "start": the soles at its start."""
    from ..demonstrations.tasks import MOTIONS

    t = as_task(task)
    spec = MOTIONS.get(t.demonstrations.metadata.get("motion", t.name))
    if spec is None:
        raise RobotError(f"task {t.name!r} has no shipped motion to play")
    import mujoco

    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.place_on_foot(robot.stand).qpos
    mujoco.mj_kinematics(m, d)
    start = {s: d.site_xpos[sid].copy() for s, sid in robot.sites.items()}
    kf = t.demonstrations.keyframes
    end = _played_feet(robot, spec, kf[0] if kf else None)
    return {"start": start, **end}


def _played_feet(robot, spec, keyframes) -> dict:
    """The soles' world positions at the end of ``record.play`` (the same steps, re-run)."""
    import mujoco

    from ..demonstrations.tasks import sole_offsets
    from ..sim import LegIK

    m = robot.model
    dt = m.opt.timestep
    n = int(round(spec.duration / dt))
    ik = LegIK(robot)
    base = ik.sole_positions(robot.stand)
    offsets = sole_offsets(spec, (np.arange(n) + 1) * dt, keyframes)
    d = mujoco.MjData(m)
    d.qpos[:] = robot.place_on_foot(robot.stand).qpos
    d.ctrl[:] = robot.full(robot.stand)
    mujoco.mj_forward(m, d)
    q = robot.stand.copy()
    for k in range(n):
        q = ik.solve(base + offsets[k], q)
        d.ctrl[:] = robot.full(q)
        mujoco.mj_step(m, d)
    mujoco.mj_kinematics(m, d)
    return {s: d.site_xpos[sid].copy() for s, sid in robot.sites.items()}


def run_state_trial(planner: StateTreePlanner, rollout: StatefulRollout) -> dict:
    """Solve and check: the record of one stateful trial.

    ``executes`` is the verdict of the path replayed as one continuous simulation from its
    root: every replayed vertex state equal to the stored one (``replay_exact``) and the last
    hold passed (the goal's verdict, run in the plan). ``motion_duration_s`` is the segments'
    time (the hold not included). The Table 1 fields (``path_length``, ``n_samples``,
    ``tree_size``, ``n_invalid``, ``smoothness``) are those of
    :func:`robots.experiments.trial.run_trial`; ``_result`` is the
    :class:`~planners.state_tree.StatePlanResult` (not JSON: pop it before writing).
    """
    t0 = time.perf_counter()
    res: StatePlanResult = planner.solve()
    plan_s = time.perf_counter() - t0
    exact = None
    if res.success and res.segments:
        replayed = rollout.replay(res.states[0], res.segments)
        exact = all(np.array_equal(a, b) for a, b in zip(replayed, res.states[1:], strict=True))
    m = res.metrics
    from .trial import smoothness

    return {
        "planner": planner.name,
        "seed": planner.config.seed,
        "success": res.success,
        "executes": bool(res.success and exact),
        "replay_exact": exact,
        "motion_duration_s": res.motion_duration if res.success else None,
        "path_length": m.path_length,
        "n_samples": m.n_samples,
        "tree_size": m.tree_size,
        "n_invalid": m.n_invalid,
        "smoothness": smoothness(res.path.numpy()),
        "iterations": m.iterations,
        "n_projection_failures": m.n_projection_failures,
        "planning_time_s": plan_s,
        "evaluator_time_s": m.evaluator_time_s,
        "goal_distance": res.goal_distance,
        "goal_reason": res.goal_reason,
        "invalid_reasons": dict(sorted(res.invalid_reasons.items())),
        "path": res.path.tolist(),
        "_result": res,
    }


def heldout_accuracy(task, robot, *, lsml: LSMLConfig | None = None, stride: int = 1) -> dict:
    """Leave-one-demonstration-out accuracy of the configuration-only and the phase manifold.

    For each demonstration k: both manifolds are trained on the others (tau from the others
    too); every ``stride``-th sample of demonstration k is projected onto each, and the
    distance from the point to its projection is measured. The phase manifold's distance is
    reported whole (phase units, [rad]) and in its configuration half alone, beside the
    configuration manifold's; each also relative to the held-out points' RMS distance from the
    training points' mean (1 = no better than the mean).

    Returns:
        {"tau": [per fold], "config": {...}, "phase": {...}, "phase_q": {...}} with the median
        and max projection distance per space over all folds, and "relative" medians.
    """
    from torchmanifold import Projection

    t = as_task(task)
    arrays = [np.asarray(a, dtype=np.float64) for a in t.demonstrations.trajectories]
    dt = float(t.demonstrations.dt)
    if len(arrays) < 2:
        raise RobotError(f"task {t.name!r} has {len(arrays)} demonstration: nothing to hold out")
    lsml = lsml or LSMLConfig()
    out = {"tau": [], "config": [], "phase": [], "phase_q": [], "config_rel": [],
           "phase_rel": []}  # fmt: skip
    for k in range(len(arrays)):
        train = [a for i, a in enumerate(arrays) if i != k]
        tau = velocity_scale(train, dt)
        held_q = arrays[k][::stride]
        held_p = phase_points(arrays[k], dt, tau)[::stride]
        for name, tr, held in (
            ("config", train, held_q),
            ("phase", [phase_points(a, dt, tau) for a in train], held_p),
        ):
            model, _ = torchmanifold.fit_lsml([torch.tensor(a) for a in tr], lsml)
            res = Projection(model)(torch.tensor(held))
            proj = res.points.detach().numpy()
            dist = np.linalg.norm(proj - held, axis=1)
            allp = np.concatenate(tr)
            spread = np.sqrt(((held - allp.mean(0)) ** 2).sum(1).mean())
            out[name].extend(dist.tolist())
            out[f"{name}_rel"].append(float(np.median(dist) / spread))
            if name == "phase":
                d = held.shape[1] // 2
                out["phase_q"].extend(np.linalg.norm(proj[:, :d] - held[:, :d], axis=1).tolist())
        out["tau"].append(tau)

    def summary(v):
        v = np.asarray(v)
        return {"median": float(np.median(v)), "p90": float(np.quantile(v, 0.9)),
                "max": float(v.max()), "n": int(len(v))}  # fmt: skip

    return {
        "task": t.name,
        "tau": out["tau"],
        "config": summary(out["config"]),
        "phase": summary(out["phase"]),
        "phase_q": summary(out["phase_q"]),
        "config_relative": float(np.median(out["config_rel"])),
        "phase_relative": float(np.median(out["phase_rel"])),
    }


def quasi_static_duration(robot, path, execution=None) -> float:
    """The executed motion duration of a quasi-static path [s]: the segments' time as
    :func:`robots.sim.time_path` times them (``execution``: the same
    :class:`~robots.sim.ExecutionConfig` the trial executed with), the final hold excluded."""
    from ..sim import ExecutionConfig, time_path

    cfg = execution or ExecutionConfig()
    from dataclasses import replace

    tt = time_path(robot, np.asarray(path, dtype=float), replace(cfg, compensate=False))
    return float(tt.vertex_times[-1])


def motion_duration(record: dict, robot=None, execution=None) -> float | None:
    """A Table 1 record's "motion duration [s]": a stateful record's own
    ``motion_duration_s`` (segments x segment time: the plan is the motion); for a
    quasi-static record (``robot`` needed) the timing of its path for execution
    (:func:`quasi_static_duration`); None for a failed plan."""
    if not record.get("success"):
        return None
    if record.get("motion_duration_s") is not None:
        return float(record["motion_duration_s"])
    if robot is None:
        raise RobotError("a quasi-static record's motion duration needs the robot")
    return quasi_static_duration(robot, record["path"], execution)


def motion_duration_row(records, planners, robot=None, execution=None) -> dict:
    """{planner: mean motion duration [s] over its successful records, or None}: the Table 1
    variant's "motion duration [s]" row (one task's records)."""
    out = {}
    for name in planners:
        vals = [motion_duration(r, robot, execution) for r in records if r["planner"] == name]
        vals = [v for v in vals if v is not None]
        out[name] = float(np.mean(vals)) if vals else None
    return out


__all__ = [
    "STATE_PLANNERS",
    "finite_difference_velocity",
    "velocity_scale",
    "phase_points",
    "PhaseTask",
    "prepare_phase_task",
    "state_planner",
    "configuration_goal",
    "world_goal",
    "WORLD_FLOW_BIAS",
    "demonstration_placement",
    "run_state_trial",
    "heldout_accuracy",
    "quasi_static_duration",
    "motion_duration",
    "motion_duration_row",
]
