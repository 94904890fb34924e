"""The trial core that Table 1, the goals experiment and sweeps share: a task's setup, one
planning trial as a JSON record, and the runner worker that runs trials.

Every robot fact comes from the task's robot (:mod:`robots.registry`): its model, ``dim``,
evaluator, execution and task frame; nothing here names a robot.

Nothing here keeps module state or changes process-wide settings: :func:`prepare_task` and
:func:`run_trial` take everything they use as arguments. :class:`TrialWorker` (a
:class:`robots.runner.Worker`) loads the robot, the evaluators and a model cache once per worker
process and sets torch to 1 thread there (the runner's in-process backend restores it).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any

import numpy as np
import torch

from planners import ConfigurationGoal, PlanningProblem, neighbour_step_size
from torchmanifold import LSMLConfig

from ..demonstrations import Task, as_task
from ..demonstrations.data import DATA_DIR
from ..exceptions import RobotError
from ..registry import RobotDriver, registry
from ..runner import Job, Worker
from ..sim import EndSupport, ExecutionConfig, RolloutConfig, swing_position
from . import planner_registry, state_trial
from .cache import load_or_train
from .planner_settings import BACKENDS, SAMPLINGS, PlannerSettings  # noqa: F401  (re-exported)


def _finite_positive(name: str, v: Any) -> None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
        raise RobotError(f"{name} must be a finite number > 0; got {v!r}")


def _vec(v) -> tuple[float, ...]:
    return tuple(float(x) for x in np.asarray(v, dtype=float).reshape(-1))


@dataclass(frozen=True)
class TaskSetup:
    """What every trial of a task shares; JSON-serialisable (:meth:`to_json`/:meth:`from_json`).

    Attributes:
        task: task name.
        source: the demonstration file, or None (a `Task` built in memory).
        checkpoint: path of the trained manifold (in the model cache).
        step_size: dx, the mean geodesic distance between neighbouring training points
            (unscaled) [rad].
        start: (dim,) the planning start: the first point of the first training trajectory.
        goal: (dim,) the default goal configuration: that trajectory's last point.
        lower: (dim,) lower corner of the sampling box [rad].
        upper: (dim,) upper corner of the sampling box [rad].
        end_support: the support phase the task ends in, or None where unknown.
        training: summary of the LSML training (see :func:`robots.experiments.cache`).
        stance: the stance foot ("l"/"r") of the task-space error; None for a fixed-base
            robot.
        trajectories: indices of the demonstrations trained on, or None (all).
        robot: the registered robot of the task (:mod:`robots.registry`); None (a setup
            written before robots were named) reads as the registry's default robot.
        query: the label of the demonstrations' planning query the start and goal are, or
            None (the first trajectory's ends).
        demo_violation: the task's known-constraint violation over every demonstrated sample
            ({quantity: {"max", "mean"}}, the reference its paths are compared with), or None
            for a task without a known constraint.
    """

    task: str
    source: str | None
    checkpoint: str
    step_size: float
    start: tuple[float, ...]
    goal: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    end_support: str | None = None
    training: dict = field(default_factory=dict)
    stance: str | None = "r"
    trajectories: tuple[int, ...] | None = None
    robot: str | None = None
    query: str | None = None
    demo_violation: dict | None = None

    def __post_init__(self) -> None:
        if self.robot is None:
            object.__setattr__(self, "robot", registry().default)
        for name in ("start", "goal", "lower", "upper"):
            object.__setattr__(self, name, _vec(getattr(self, name)))
        dims = {len(getattr(self, n)) for n in ("start", "goal", "lower", "upper")}
        if len(dims) != 1:
            raise RobotError(f"TaskSetup {self.task!r}: start, goal, lower, upper differ in size")
        _finite_positive("step_size", self.step_size)
        if self.trajectories is not None:
            object.__setattr__(self, "trajectories", tuple(int(i) for i in self.trajectories))

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        for name in ("start", "goal", "lower", "upper"):
            d[name] = list(d[name])
        if d["trajectories"] is not None:
            d["trajectories"] = list(d["trajectories"])
        return d

    def job_json(self) -> dict[str, Any]:
        """:meth:`to_json` without what differs between a fresh training and a cache hit (the
        training summary's timings and its ``cached``/``retrained`` flags): the setup of a
        job's params, so that job params, and so resumes, never depend on the cache."""
        d = self.to_json()
        d["training"] = {
            k: v
            for k, v in dict(d.get("training") or {}).items()
            if k not in ("time_s", "cached", "retrained") and not k.endswith("_time_s")
        }
        return d

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TaskSetup:
        """A setup from :meth:`to_json`'s form (also the older forms this project wrote: the
        keys in :data:`LEGACY_SETUP_KEYS` are read and ignored).

        Raises:
            RobotError: not a table, an unknown key or a missing one, named (as
                :meth:`PlannerSettings.from_json` does).
        """
        if not isinstance(data, Mapping):
            raise RobotError(f"a task setup is a table of its fields; got {data!r}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known - set(LEGACY_SETUP_KEYS))
        if unknown:
            raise RobotError(f"unknown task setup key(s) {unknown}; known: {sorted(known)}")
        required = [f.name for f in fields(cls) if f.default is MISSING
                    and f.default_factory is MISSING]  # fmt: skip
        missing = [k for k in required if k not in data]
        if missing:
            raise RobotError(f"task setup: missing key(s) {missing}")
        return cls(**{k: v for k, v in data.items() if k in known})


LEGACY_SETUP_KEYS = ("tolerance",)
"""Keys of task setups written by earlier versions, read and ignored: ``tolerance`` (now
``tolerance_steps * step_size`` from the planner settings)."""


def _source(task: Task | str | os.PathLike) -> str | None:
    if isinstance(task, Task):
        return None
    s = os.fspath(task)
    if "/" not in s and os.sep not in s and not s.endswith(".json"):
        shipped = DATA_DIR / f"{s}.json"
        if shipped.is_file():
            return str(shipped)
        found = registry().shipped_task(s)
        if found is not None:
            return str(found[1])
    return os.path.abspath(s)


def task_driver(task: Task | str | os.PathLike) -> RobotDriver:
    """The registry driver of the robot a task (a `Task`, a shipped name, a file) names."""
    return registry().driver(as_task(task).robot)


def _check_robot(robot, drv: RobotDriver, task: str) -> None:
    joints = tuple(getattr(robot, "planning_joints", ()))
    if joints != tuple(drv.planning_joints):
        raise RobotError(
            f"task {task!r} is of the robot {drv.name!r} (planning joints "
            f"{list(drv.planning_joints)}); the robot given plans {list(joints)}"
        )


def prepare_task(
    task: Task | str | os.PathLike,
    cache_dir: str | os.PathLike,
    *,
    lsml: LSMLConfig | None = None,
    robot=None,
    bound_margin: float = 0.5,
    bound_floor: float = 0.1,
    trajectories: Sequence[int] | None = None,
    query: int | None = None,
) -> TaskSetup:
    """Train the task's manifold (or load the cached one) and derive what its trials share.

    The sampling box is the training trajectories' bounding box widened on each side by
    ``bound_margin`` times its extent (at least ``bound_floor``), clipped to the joint limits
    (and widened to hold a query's start and goal).

    The planning problem: where the demonstrations' metadata lists planning ``queries``
    (start/goal configurations between the demonstrated ones), query
    ``query`` (default the first); else the first training trajectory's ends.

    Args:
        task: a `Task`, a shipped task's name ("step") or a demonstration file's path.
        cache_dir: the model cache folder (see :mod:`robots.experiments.cache`).
        lsml: training settings (default: the task's robot's, ``RobotDriver.lsml``).
        robot: the task's robot, loaded (default: its driver loads it), for the joint limits;
            it must plan the joints the task's demonstrations have.
        bound_margin: widening of the box per side, a fraction of its extent (finite, >= 0).
        bound_floor: least widening per side [rad] (finite, >= 0).
        trajectories: indices of the demonstrations to train on (a sweep's first n, a goals
            experiment's family without its held-out members); None = all. The first one gives
            the start and the default goal.
        query: index into the demonstrations' ``metadata["queries"]``; None = the first (for
            files that list queries).

    Raises:
        RobotError: a bad task, index or bound setting, or a demonstrated sample outside the
            joint limits (a missing or invalid file raises
            :class:`~robots.demonstrations.DemonstrationFormatError`, a RobotError).
    """
    for name, v in (("bound_margin", bound_margin), ("bound_floor", bound_floor)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
            raise RobotError(f"{name} must be a finite number >= 0; got {v!r}")
    t = as_task(task)
    demos = t.demonstrations
    n = len(demos.trajectories)
    if trajectories is None:
        sel = list(range(n))
    else:
        sel = [int(i) for i in trajectories]
        if not sel or len(set(sel)) != len(sel) or not all(0 <= i < n for i in sel):
            raise RobotError(
                f"task {t.name!r}: trajectories must be distinct indices in [0, {n}); "
                f"got {list(trajectories)!r}"
            )
    drv = registry().driver(t.robot)
    if robot is None:
        robot = drv.load()
    _check_robot(robot, drv, t.name)
    queries = demos.metadata.get("queries")
    if query is not None and not queries:
        raise RobotError(f"task {t.name!r}: its demonstrations list no planning queries")
    if queries:
        qi = 0 if query is None else query
        if isinstance(qi, bool) or not isinstance(qi, int) or not 0 <= qi < len(queries):
            raise RobotError(
                f"task {t.name!r}: query must be an index in [0, {len(queries)}); got {query!r}"
            )
    arrays = [np.asarray(demos.trajectories[i], dtype=np.float64) for i in sel]
    labels = demos.trajectory_labels()
    for i, a in zip(sel, arrays, strict=True):  # no training on what the robot cannot reach
        robot.check(a, name=f"task {t.name!r}, {labels[i]} trajectory: sample")
    trajs = [torch.tensor(a) for a in arrays]
    lsml = drv.lsml(t.name) if lsml is None else lsml
    model, training, path = load_or_train(cache_dir, t.name, trajs, lsml, robot=drv.name)
    dx = neighbour_step_size(model, trajs)
    lower, upper = sampling_box(arrays, robot, bound_margin, bound_floor)
    start, goal, label = arrays[0][0], arrays[0][-1], None
    if queries:
        qu = queries[qi]
        start = robot.check(np.asarray(qu["start"], dtype=np.float64), f"query {qi} start")
        goal = robot.check(np.asarray(qu["goal"], dtype=np.float64), f"query {qi} goal")
        lower = np.minimum(lower, np.minimum(start, goal))
        upper = np.maximum(upper, np.maximum(start, goal))
        label = str(qu.get("label", qi))
    return TaskSetup(
        task=t.name,
        source=_source(task),
        checkpoint=str(path),
        step_size=float(dx),
        start=start,
        goal=goal,
        lower=lower,
        upper=upper,
        end_support=t.end_support,
        training=training,
        stance=None if drv.fixed_base else task_stance(t),
        trajectories=None if trajectories is None else tuple(sel),
        robot=drv.name,
        query=label,
        demo_violation=drv.demonstrations_measure(robot, t.name, arrays),
    )


def sampling_box(trajectories, robot, margin: float, floor: float):
    """The sampling box of a task: the demonstrations' bounding box widened on each side by
    ``margin`` of its extent (at least ``floor``), clipped to the joint limits.

    Args:
        trajectories: (T_i, dim) arrays [rad].
        robot: gives the planning joints' limits.
        margin: widening per side, as a fraction of the extent.
        floor: least widening per side [rad].

    Returns:
        lower, upper: (dim,) arrays [rad].
    """
    allq = np.concatenate([np.asarray(t, dtype=np.float64) for t in trajectories])
    lo, hi = allq.min(0), allq.max(0)
    pad = np.maximum(margin * (hi - lo), floor)
    return np.maximum(lo - pad, robot.planning_lower), np.minimum(hi + pad, robot.planning_upper)


def task_stance(task) -> str:
    """The stance foot of a :class:`Task`: its target's, else the right foot."""
    return task.target.stance_foot if task.target is not None else "r"


def smoothness(path: np.ndarray) -> float:
    """:func:`planners.metrics.smoothness_nrmse` (the mean nRMSE of a cubic fit per joint,
    normalised by the joint's range over the path) computed without LAPACK.

    The planner's value comes from ``torch.linalg.lstsq``, whose MKL kernels can differ in the
    last bit between processes (memory alignment), which would make records depend on the
    worker count. Here the cubic basis is orthonormalised by modified Gram-Schmidt with
    NumPy's elementwise operations and pairwise sums, which give the same bits in any process;
    the value equals the planner's to rounding (about 1e-16).

    Args:
        path: (T, D) path.
    """
    p = np.asarray(path, dtype=np.float64)
    t = p.shape[0]
    if t <= 4:
        return 0.0
    s = np.linspace(0.0, 1.0, t)
    basis = []
    for k in range(4):
        v = s**k
        for q in basis:
            v = v - (q * v).sum() * q
        basis.append(v / np.sqrt((v * v).sum()))
    resid = p.copy()
    for q in basis:
        resid = resid - q[:, None] * (q[:, None] * p).sum(0)[None, :]
    rmse = np.sqrt((resid * resid).mean(0))  # (D,)
    r = p.max(0) - p.min(0)
    moving = r > 0
    if not moving.any():
        return 0.0
    return float((rmse[moving] / r[moving]).mean())


def task_goal(q, tolerance: float, end_support: str | None) -> ConfigurationGoal:
    """The goal of a task's trial: within ``tolerance`` of q [rad] in the planner's metric,
    and, where the task names an end support, arrived at in that support phase (the rollout
    of the edge into q reports it: :class:`robots.sim.EndSupport`).

    Args:
        q: (dim,) goal configuration [rad].
        tolerance: goal tolerance in the planner's metric [rad].
        end_support: "double", "left", "right", or None (any).
    """
    arrival = None if end_support is None else EndSupport(end_support)
    return ConfigurationGoal(np.asarray(q, dtype=np.float64), tolerance, arrival=arrival)


def run_trial(
    setup: TaskSetup,
    planner: str,
    seed: int,
    settings: PlannerSettings | None = None,
    *,
    robot,
    evaluator,
    models: dict | None = None,
    goal: Sequence[float] | None = None,
    execution: ExecutionConfig | None = None,
    target: Sequence[float] | None = None,
) -> dict:
    """One planning run as a JSON record.

    Args:
        setup: the task's setup (:func:`prepare_task`).
        planner: a name in the planner registry (``robots.experiments.PLANNERS``).
        seed: the planner's seed, in [0, 2**63).
        settings: planner settings (default: Table 1's).
        robot: the task's robot, loaded (``setup.robot``'s driver loads it).
        evaluator: the evaluator judging every expansion (the driver's
            :meth:`~robots.registry.RobotDriver.evaluator` for the task).
        models: a cache {checkpoint path: model} to reuse loaded manifolds across calls.
        goal: (dim,) goal configuration instead of ``setup.goal`` (the goals experiment).
        execution: if given, a successful path is also executed as one continuous motion
            (:func:`robots.sim.execute`, judged by ``evaluator``'s thresholds).
        target: (3,) target of the robot's task frame [m] (``RobotDriver.task_frame``: a
            swing sole in the stance frame, a tool site) for the execution's task-space error;
            default: where the goal configuration puts it.

    Returns:
        A JSON-serialisable dict: ``task``, ``robot``, ``planner``, ``seed``, ``settings``,
        ``goal``,
        ``status``, ``stop_reason`` (:attr:`planners.PlanResult.stop_reason`), ``success``,
        ``end`` (how the path ends: :attr:`planners.PlanResult.end`), ``n_connection_failures``,
        the paper's metrics (``path_length``, ``n_samples``, ``tree_size``, ``n_invalid``,
        ``smoothness`` (see :func:`smoothness`)), ``iterations``, ``n_projection_failures``,
        ``goal_distance``, ``invalid_reasons``, ``path``, timings ``planning_time_s``,
        ``evaluator_time_s``; with ``execution`` also ``executable``,
        ``exec_reason``, ``exec_failed_segment``, ``task_error_mm``, ``end_support`` (the
        physical support phase at the end) and ``execution_time_s``. A path that was not found
        is not executed: ``executable`` False, ``exec_reason`` "no path", the rest None.
        For a task with a known constraint (the robot's driver measures one) also
        ``violation`` ({quantity: {"max", "mean"}} along the path; None without a path), and
        the driver's own execution fields (e.g. ``tracking_error_rad``, ``exec_violation``).
        A stateful planner's record (``cRRT-state``, ``mRRT-state``) also has
        ``segment_time_s``, ``motion_duration_s``, ``replay_exact`` and ``goal_reason``, its
        ``step_size`` is the state planners' step, and its execution is its own plan replayed
        (:func:`robots.experiments.state_trial.execution_fields`).

    Raises:
        RobotError: an unknown planner, a bad seed or goal.
    """
    settings = settings or PlannerSettings()
    plan = planner_registry.get(planner)  # a typo fails before any work
    drv = registry().driver(setup.robot)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise RobotError(f"seed must be an integer in [0, 2**63); got {seed!r}")
    goal_q = np.asarray(setup.goal if goal is None else goal, dtype=np.float64)
    if goal_q.shape != (len(setup.start),) or not np.isfinite(goal_q).all():
        raise RobotError(f"goal must be a finite ({len(setup.start)},) configuration; got {goal!r}")
    dx = settings.step_scale * setup.step_size
    t = lambda v: torch.tensor(v, dtype=torch.float64)  # noqa: E731
    problem = PlanningProblem(
        t(setup.start),
        task_goal(goal_q, settings.tolerance_steps * dx, setup.end_support),
        t(setup.lower),
        t(setup.upper),
        names=tuple(robot.planning_joints),
    )
    models = {} if models is None else models
    result = plan(problem, evaluator, setup, settings, seed, models)
    m = result.metrics
    rec = {
        "task": setup.task,
        "robot": setup.robot,
        "planner": planner,
        "seed": seed,
        "settings": settings.to_json(),
        "goal": goal_q.tolist(),
        "step_size": dx,
        "status": result.status.value,
        "stop_reason": result.stop_reason,
        "success": result.success,
        "path_length": m.path_length,
        "n_samples": m.n_samples,
        "tree_size": m.tree_size,
        "n_invalid": m.n_invalid,
        "smoothness": smoothness(result.path.numpy()),  # the planner's, reproducibly
        "iterations": m.iterations,
        "n_projection_failures": m.n_projection_failures,
        "planning_time_s": m.wall_time_s,
        "evaluator_time_s": m.evaluator_time_s,
        "goal_distance": result.goal_distance,
        "end": result.end,
        "n_connection_failures": m.n_connection_failures,
        "invalid_reasons": dict(sorted(result.invalid_reasons.items())),
        "path": result.path.tolist(),
    }
    path = result.path.numpy() if result.success else np.asarray([setup.start])
    measured = drv.measure(robot, setup.task, path)  # None: no known constraint
    if measured is not None:
        rec["violation"] = measured if result.success else None
    stateful = state_trial.is_state_planner(planner)  # the plan is the motion
    if stateful:
        rec.update(state_trial.record_fields(result, setup, evaluator, models, settings))
    if execution is not None and stateful:
        rec.update(state_trial.execution_fields(result, rec, setup, robot, evaluator, models,
                                                goal_q, target))  # fmt: skip
    elif execution is not None:
        rec.update(_execute(setup, result, robot, evaluator, execution, goal_q, target, drv))
    return json.loads(json.dumps(rec))  # plain JSON types (no numpy scalars)


def _execute(setup, result, robot, evaluator, execution, goal_q, target, drv) -> dict:
    if not result.success:
        return {"executable": False, "exec_reason": "no path", "exec_failed_segment": None,
                "task_error_mm": None, "end_support": None, "execution_time_s": 0.0}  # fmt: skip
    t0 = time.perf_counter()
    if target is None:
        target = drv.task_point(robot, goal_q, setup.stance)
    target = np.asarray(target, dtype=np.float64)
    if target.shape != (3,) or not np.isfinite(target).all():
        raise RobotError(f"target must be a finite (3,) position [m]; got {target!r}")
    out = drv.execute(
        robot,
        evaluator,
        result.path.numpy(),
        execution,
        task=setup.task,
        stance=setup.stance,
        end_support=setup.end_support,
        target=target,
    )
    return {**out, "execution_time_s": time.perf_counter() - t0}


def _config_key(d: Mapping | None) -> str:
    return json.dumps(d or {}, sort_keys=True)


def rollout_config(d: Mapping[str, Any] | None) -> RolloutConfig:
    """A :class:`RolloutConfig` from a dict of its fields (missing: defaults, ``nthread=1``)."""
    from ..sim.support import SupportThresholds

    d = dict(d or {})
    d.setdefault("nthread", 1)
    if isinstance(d.get("support"), Mapping):
        d["support"] = SupportThresholds(**d["support"])
    try:
        return RolloutConfig(**d)
    except TypeError as e:
        raise RobotError(f"bad rollout settings {sorted(d)}: {e}") from None


def execution_config(d: Mapping[str, Any] | None) -> ExecutionConfig:
    """An :class:`ExecutionConfig` from a dict of its fields (missing: defaults)."""
    try:
        return ExecutionConfig(**dict(d or {}))
    except TypeError as e:
        raise RobotError(f"bad execution settings {sorted(d or {})}: {e}") from None


class TrialWorker(Worker):
    """Runs trial jobs for :func:`robots.runner.run_jobs`.

    ``setup(context)``: context is None or a dict with an optional ``"rollout"`` (the
    floating-base rollout's :class:`RolloutConfig` fields as a dict, default
    ``RolloutConfig(nthread=1)``; a robot whose evaluator takes other settings ignores it, see
    its driver). It sets torch to 1 thread; each job's robot (its setup's) is loaded on first
    use, once per worker.

    ``run(job)``: ``job.params`` is a :class:`~robots.experiments.trial_spec.TrialSpec`'s
    JSON (read strictly: an unknown key or a bad value fails the job with its name); its
    ``rollout`` overrides the context's for this job, its ``labels`` are copied into the
    record first. Returns :func:`run_trial`'s record.
    One evaluator is built per robot, task and distinct rollout config, one model per
    checkpoint.
    """

    def setup(self, context: Any) -> None:
        torch.set_num_threads(1)
        ctx = dict(context or {})
        self.registry = registry()
        self.robots: dict[str, Any] = {}
        self.default_rollout = ctx.get("rollout")
        self.evaluators: dict[tuple[str, str, str], Any] = {}
        self.models: dict = {}

    def robot(self, name: str):
        """The robot ``name``, loaded once per worker."""
        if name not in self.robots:
            self.robots[name] = self.registry.driver(name).load()
        return self.robots[name]

    def evaluator(self, robot: str, task: str, rollout: Mapping | None):
        key = (robot, task, _config_key(rollout))
        if key not in self.evaluators:
            drv = self.registry.driver(robot)
            self.evaluators[key] = drv.evaluator(self.robot(robot), task, rollout)
        return self.evaluators[key]

    def run(self, job: Job) -> dict[str, Any]:
        from .trial_spec import TrialSpec

        spec = TrialSpec.from_json(job.params)  # strict: a bad key or value is named
        setup = spec.setup
        rollout = self.default_rollout if spec.rollout is None else spec.rollout
        rec = run_trial(
            setup,
            spec.planner,
            spec.seed,
            spec.settings,
            robot=self.robot(setup.robot),
            evaluator=self.evaluator(setup.robot, setup.task, rollout),
            models=self.models,
            goal=spec.goal,
            execution=spec.execution,
            target=spec.target,
        )
        return {**spec.labels, **rec}

    def close(self) -> None:
        for ev in self.evaluators.values():
            close = getattr(ev, "close", None)
            if close is not None:
                close()
        self.evaluators.clear()
        self.models.clear()
        self.robots.clear()


__all__ = [
    "PlannerSettings",
    "TaskSetup",
    "prepare_task",
    "run_trial",
    "task_goal",
    "task_driver",
    "swing_position",
    "smoothness",
    "TrialWorker",
    "rollout_config",
    "execution_config",
]
