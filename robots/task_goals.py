"""Task-space goals: a goal configuration on a learned manifold whose swing foot reaches a target.

The target is the swing sole's centre relative to the stance sole, in the stance frame of
:func:`robots.sim.execution.relative_swing` (origin at the stance sole's centre, z up, x along the
stance sole's heading; the stance sole flat on the floor), optionally with a yaw.

Method: tangent-projected, damped Gauss-Newton (Levenberg-Marquardt) steps on the manifold,
from R starts at once. With p(x) the swing-sole position from :class:`robots.Kinematics`
(pytorch-kinematics, batched, differentiable), e = p(x) - p*, J = de/dx (B, 3, D) by autograd
and Q = orth(H(x)) (B, D, d) the learned tangent basis, each start takes

    du = -(A^T A + lambda I)^{-1} A^T e,    A = J Q,    x <- Proj(clip(x + s Q du)),

with the step capped at ``max_step`` neighbour scales, clipped to the joint limits and put back
on the manifold by :class:`torchmanifold.Projection` started at x. A step that does not lower
the error is refused and that start's trust factor s is halved (it grows back by 1.5 up to 1
after a success). The starts are the R training points (the model's anchors) whose swing feet
are nearest the target. The candidates that reach the target (error <= ``reach_tol``) are then
checked statically by the evaluator (placed at q, servos held at q: valid), and must end in the
task's support phase; the best one that passes is the goal.

On the manifold, twice over: the learned tangent field is not integrable, so a point reached by
tangential moves from a training point ("previous" projection start) can lie some way from its
projection started at the nearest training point, which is what mRRT measures
(``ManifoldRRTConfig.manifold_tolerance``). ``max_off_manifold`` refuses such candidates (as not
reached); ``projection_start="anchor"`` projects every step from the nearest training point
instead, and "auto" tries "previous", then "anchor". Every result reports ``off_manifold``.
The defaults are the safe ones: "auto", and ``max_off_manifold`` at
:data:`MANIFOLD_MARGIN` times the experiments' mRRT ``manifold_tolerance``
(:meth:`TaskGoalConfig.for_mrrt` ties it to another one). Among the candidates that pass, the
least foot error wins (any error below ``tol`` counts as ``tol``), ties going to the one
nearest the manifold.

Expected failures are a status in the result, not an exception: "unreachable" (no start got
within ``reach_tol`` on the manifold; the message says "unreachable: best error X mm on the
manifold", the best candidate that mRRT would accept) or "unstable" (some reached, none passed
the static check). :meth:`TaskGoalResult.raise_for_status` turns them into
:class:`UnreachableGoalError` / :class:`UnstableGoalError` for callers that prefer exceptions.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import torch

from planners import Goal
from torchmanifold import LSML, Projection, ProjectionConfig

from .exceptions import InvalidConfigurationError, RobotError
from .sim import EndSupport, Kinematics, Robot, RolloutEvaluator

SUPPORTS = ("double", "left", "right")
FEET = ("l", "r")
"""The stance and swing feet's short names (:class:`robots.sim.Support` sides)."""
PROJECTION_STARTS = ("previous", "anchor", "auto")
MRRT_MANIFOLD_TOLERANCE = 0.05
"""mRRT's ``manifold_tolerance`` in the experiments
(``robots.experiments.PlannerSettings.manifold_tolerance``) [rad]; a test keeps them equal."""
MANIFOLD_MARGIN = 0.9
"""A goal must lie within this fraction of mRRT's ``manifold_tolerance`` of the manifold (a
margin, so that mRRT's own check never refuses it)."""


class UnreachableGoalError(RobotError):
    """No configuration on the manifold brings the swing foot within tolerance of the target.

    Attributes:
        best_error: the smallest foot error found [m].
    """

    def __init__(self, message: str, best_error: float) -> None:
        super().__init__(message)
        self.best_error = best_error


class UnstableGoalError(RobotError):
    """Configurations reach the target, but none passes the static check."""


@dataclass(frozen=True)
class TaskGoalConfig:
    """Settings of the task-space goal solver.

    Attributes:
        n_starts: R, training points the solver starts from (those whose feet are nearest).
        max_iter: Gauss-Newton iterations per start.
        tol: a start stops once its foot error is below this [m].
        reach_tol: the best error above this means "unreachable" [m].
        damping: lambda, Levenberg damping [m^2].
        max_step: cap of one step's length, in neighbour scales of the model.
        yaw_weight: weight of the yaw error when a target yaw is given [m/rad].
        static_check: run the evaluator's static check (placement stable, support phase).
        projection: settings of the projection back onto the manifold after each step.
        projection_start: where each step's projection starts (default "auto"):
            "previous" (the iterate before the step: the goal is reached by tangential moves
            from a training point), "anchor" (the nearest training point, as
            :class:`torchmanifold.Projection` does by default and as mRRT checks that its goal
            is on the manifold; the reachable set is then patched together from the anchors'
            neighbourhoods and the solver can stall a few mm short), or "auto" ("previous",
            then "anchor" if that found no goal; the result with a goal, else the one with the
            smaller error).
        max_off_manifold: refuse a candidate whose distance from its own projection (started
            at the nearest training point: mRRT's ``manifold_tolerance`` check) exceeds this
            [rad] (default ``MANIFOLD_MARGIN * MRRT_MANIFOLD_TOLERANCE`` = 0.045); None: no
            such check.
    """

    n_starts: int = 8
    max_iter: int = 100
    tol: float = 2e-4
    reach_tol: float = 3e-3
    damping: float = 1e-6
    max_step: float = 1.0
    yaw_weight: float = 0.05
    static_check: bool = True
    projection: ProjectionConfig = field(default_factory=ProjectionConfig)
    projection_start: str = "auto"
    max_off_manifold: float | None = MANIFOLD_MARGIN * MRRT_MANIFOLD_TOLERANCE

    @classmethod
    def for_mrrt(cls, manifold_tolerance: float, **kw) -> TaskGoalConfig:
        """The safe settings for an mRRT of this ``manifold_tolerance`` [rad]: the off-manifold
        limit at ``MANIFOLD_MARGIN`` of it; other fields as given or by default."""
        return cls(max_off_manifold=MANIFOLD_MARGIN * manifold_tolerance, **kw)

    def __post_init__(self) -> None:
        if self.projection_start not in PROJECTION_STARTS:
            raise InvalidConfigurationError(
                f"projection_start must be one of {PROJECTION_STARTS}; "
                f"got {self.projection_start!r}"
            )
        v = self.max_off_manifold
        if v is not None and (
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0
        ):
            raise InvalidConfigurationError(
                f"max_off_manifold must be a finite number > 0 [rad] or None; got {v!r}"
            )
        for name in ("n_starts", "max_iter"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidConfigurationError(f"{name} must be an integer >= 1; got {v!r}")
        for name in ("tol", "reach_tol", "damping", "max_step", "yaw_weight"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InvalidConfigurationError(f"{name} must be a finite number; got {v!r}")
            if v <= 0:
                raise InvalidConfigurationError(f"{name} must be > 0; got {v!r}")
        if self.tol > self.reach_tol:
            raise InvalidConfigurationError(
                f"tol ({self.tol}) must not exceed reach_tol ({self.reach_tol})"
            )


@dataclass
class TaskGoalResult:
    """Outcome of :func:`solve_task_goal`.

    Attributes:
        status: "ok", "unreachable" or "unstable".
        message: "ok", "unreachable: best error X mm" or why the reached goals were refused.
        q: (D,) the goal configuration (the best candidate, also when status is not "ok")
            [rad].
        swing_position: (3,) achieved swing-sole position in the stance frame (kinematics) [m].
        swing_yaw: achieved swing-sole yaw relative to the stance sole [rad].
        error: |swing_position - target| [m].
        yaw_error: |swing_yaw - target yaw| [rad], or None when no yaw was asked.
        support: the support phase the static check ended in ("" when not checked).
        manifold_residual: tangential residual of the goal's last projection [rad].
        off_manifold: distance of the goal from its projection started at the nearest
            training point (what mRRT's ``manifold_tolerance`` bounds) [rad].
        candidates: (R, D) every start's end point [rad].
        candidate_errors: (R,) their foot errors [m].
        candidate_static: R strings: the static check's reason per candidate ("ok", the
            evaluator's reason, "wrong support: ...", "off the manifold: ..." or "not
            reached").
        candidate_off_manifold: (R,) their ``off_manifold`` [rad].
        iterations: iterations run.
        time_s: wall time [s].
        projection_start: the projection start the result was found with ("previous" or
            "anchor"; see :class:`TaskGoalConfig`).
        target: (3,) the target asked for [m].
        target_yaw: the yaw asked for [rad], or None.
        end_support: the support phase asked for, or None.
        stance: the stance foot the target is relative to ("l" or "r"), or None.
    """

    status: str
    message: str
    q: np.ndarray
    swing_position: np.ndarray
    swing_yaw: float
    error: float
    yaw_error: float | None
    support: str
    manifold_residual: float
    off_manifold: float
    candidates: np.ndarray
    candidate_errors: np.ndarray
    candidate_static: list[str]
    candidate_off_manifold: np.ndarray
    iterations: int
    time_s: float
    projection_start: str = "previous"
    target: np.ndarray | None = None
    target_yaw: float | None = None
    end_support: str | None = None
    stance: str | None = None

    @property
    def success(self) -> bool:
        return self.status == "ok"

    @property
    def error_mm(self) -> float:
        return 1e3 * self.error

    def raise_for_status(self) -> TaskGoalResult:
        """Return self if status is "ok", else raise the matching error.

        Raises:
            UnreachableGoalError: status "unreachable" (``best_error`` in [m]).
            UnstableGoalError: status "unstable".
        """
        if self.status == "unreachable":
            raise UnreachableGoalError(self.message, self.error)
        if self.status == "unstable":
            raise UnstableGoalError(self.message)
        return self


def swing_pose(
    kin: Kinematics, q: torch.Tensor, stance: str = "r"
) -> tuple[torch.Tensor, torch.Tensor]:
    """Swing-sole position and yaw in the stance frame, differentiable: (B, D) -> (B, 3), (B,).

    Args:
        kin: the kinematics.
        q: (B, D) planning configurations [rad].
        stance: "l" or "r".
    """
    feet = kin.foot_poses(q, stance=stance)
    swing = "l" if stance == "r" else "r"
    ts, tw = feet[stance], feet[swing]
    psi = torch.atan2(ts[:, 1, 0], ts[:, 0, 0])
    c, s = psi.cos(), psi.sin()
    d = tw[:, :3, 3] - ts[:, :3, 3]  # (B, 3)
    pos = torch.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], -1)
    yaw = torch.atan2(tw[:, 1, 0], tw[:, 0, 0]) - psi
    return pos, torch.atan2(yaw.sin(), yaw.cos())


def solve_task_goal(
    robot: Robot,
    model: LSML,
    target,
    target_yaw: float | None = None,
    stance: str = "r",
    end_support: str | None = None,
    evaluator: RolloutEvaluator | None = None,
    config: TaskGoalConfig | None = None,
    kinematics: Kinematics | None = None,
) -> TaskGoalResult:
    """A configuration on the learned manifold whose swing sole reaches a target.

    In four parts: the checks of the arguments (:func:`_check_arguments`), the least-squares
    loop on the manifold (:func:`_least_squares`), the static check of the candidates that
    reach the target (:func:`_static_check`) and the choice among them (:func:`_choose`).

    Args:
        robot: a robot with feet (:class:`robots.sim.Robot`).
        model: the task's learned manifold (D = the robot's ``dim`` planning joints).
        target: (3,) swing-sole position in the stance frame [m].
        target_yaw: optional swing-sole yaw relative to the stance sole [rad].
        stance: the stance foot, "l" or "r" (the shipped tasks stand on the right foot).
        end_support: the support phase the goal must be in ("double", "left", "right"), or
            None to accept any; e.g. ``robots.demonstrations.TASKS[task].end_support``.
        evaluator: for the static check; default a fresh ``RolloutEvaluator``.
        config: solver settings (default :class:`TaskGoalConfig`: the safe ones).
        kinematics: optional :class:`Kinematics` to reuse (float64).

    Returns:
        A :class:`TaskGoalResult`; "unreachable" and "unstable" are statuses, not exceptions.

    Raises:
        InvalidConfigurationError: bad target, stance, support or model dimension.
    """
    t0 = time.perf_counter()
    cfg = config or TaskGoalConfig()
    target = _check_arguments(robot, model, target, stance, end_support)
    kin = kinematics or Kinematics(robot)
    if cfg.projection_start == "auto":
        args = (robot, model, target, target_yaw, stance, end_support, evaluator)
        first = solve_task_goal(*args, replace(cfg, projection_start="previous"), kin)
        if first.success:
            return first
        second = solve_task_goal(*args, replace(cfg, projection_start="anchor"), kin)

        def rank(res: TaskGoalResult) -> tuple:  # a goal; then on the manifold; then the error
            lim = cfg.max_off_manifold
            return (not res.success, lim is not None and res.off_manifold > lim, res.error)

        best = min(first, second, key=rank)
        best.time_s = time.perf_counter() - t0
        return best
    fit = _least_squares(robot, model, kin, target, target_yaw, stance, cfg)
    r = len(fit.x)
    lim = cfg.max_off_manifold
    near = fit.errors <= cfg.reach_tol
    on = np.ones(r, bool) if lim is None else fit.off <= lim
    static = ["not reached"] * r
    for i in np.flatnonzero(near & ~on):
        static[i] = f"off the manifold: {fit.off[i]:.3g} rad (limit {lim:.3g})"
    supports = [""] * r
    _static_check(robot, evaluator, cfg, fit.x, near & on, end_support, static, supports)
    best, status, message = _choose(fit, near & on, on, static, cfg)
    yaw_b = float(fit.yaw[best])
    yaw_err = None
    if target_yaw is not None:
        yaw_err = abs(math.atan2(math.sin(yaw_b - target_yaw), math.cos(yaw_b - target_yaw)))
    return TaskGoalResult(
        status=status,
        message=message,
        q=fit.x[best],
        swing_position=fit.pos[best].copy(),
        swing_yaw=yaw_b,
        error=float(fit.errors[best]),
        yaw_error=yaw_err,
        support=supports[best],
        manifold_residual=float(fit.residual[best]),
        off_manifold=float(fit.off[best]),
        candidates=fit.x,
        candidate_errors=fit.errors,
        candidate_static=static,
        candidate_off_manifold=fit.off,
        iterations=fit.iterations,
        time_s=time.perf_counter() - t0,
        projection_start=cfg.projection_start,
        target=target.copy(),
        target_yaw=target_yaw,
        end_support=end_support,
        stance=stance,
    )


def check_stance(robot, stance: str) -> None:
    """A task-space goal's stance foot: one of the robot's feet ("l" or "r", the sides of
    :class:`robots.sim.Support`); a robot without feet has no such goal.

    Raises:
        InvalidConfigurationError: a fixed-base robot, or another stance.
    """
    if not isinstance(robot, Robot) or getattr(robot, "sites", None) is None:
        raise InvalidConfigurationError(
            "a task-space goal on the manifold places the swing foot relative to the stance "
            f"foot; {type(robot).__name__} has no feet (a fixed-base robot's targets: its "
            "registry driver's solve_target)"
        )
    if stance not in FEET:
        raise InvalidConfigurationError(f"stance must be 'l' or 'r'; got {stance!r}")


def _check_arguments(
    robot, model: LSML, target, stance: str, end_support: str | None
) -> np.ndarray:
    """The target as a (3,) float array, after checking every argument of the solver."""
    target = np.asarray(target, dtype=float)
    if target.shape != (3,) or not np.isfinite(target).all():
        raise InvalidConfigurationError(f"target must be a finite (3,) array [m]; got {target}")
    check_stance(robot, stance)
    if end_support is not None and end_support not in SUPPORTS:
        raise InvalidConfigurationError(
            f"end_support must be one of {SUPPORTS} or None; got {end_support!r}"
        )
    if model.ambient_dim != robot.dim:
        raise InvalidConfigurationError(
            f"the model must live in the robot's {robot.dim} planning joints; "
            f"got D={model.ambient_dim}"
        )
    return target


@dataclass
class _Fit:
    """The least-squares loop's end points.

    Attributes:
        x: (R, D) every start's end point [rad].
        errors: (R,) their foot errors [m].
        pos: (R, 3) their swing-sole positions in the stance frame [m].
        yaw: (R,) their swing-sole yaws [rad].
        off: (R,) their distances from their projections started at the nearest training
            point [rad].
        residual: (R,) tangential residual of each one's last projection [rad].
        iterations: iterations run.
    """

    x: np.ndarray
    errors: np.ndarray
    pos: np.ndarray
    yaw: np.ndarray
    off: np.ndarray
    residual: np.ndarray
    iterations: int


def _least_squares(robot, model, kin, target, target_yaw, stance, cfg) -> _Fit:
    """Damped Gauss-Newton on the manifold from the R training points whose feet are
    nearest the target (the module docstring's method)."""
    dtype = kin.dtype
    tgt = torch.tensor(target, dtype=dtype)
    lo = torch.tensor(robot.planning_lower, dtype=dtype)
    hi = torch.tensor(robot.planning_upper, dtype=dtype)

    def residual(x: torch.Tensor) -> torch.Tensor:  # (B, D) -> (B, 3 or 4)
        pos, yaw = swing_pose(kin, x, stance)
        r = pos - tgt
        if target_yaw is None:
            return r
        dy = yaw - target_yaw
        return torch.cat([r, cfg.yaw_weight * torch.atan2(dy.sin(), dy.cos())[:, None]], 1)

    anchors = model.anchors.to(dtype)
    with torch.no_grad():
        start_err = residual(anchors).norm(dim=1)
    r = min(cfg.n_starts, len(anchors))
    x = anchors[start_err.argsort()[:r]].clone()  # (R, D)
    proj = Projection(model, cfg.projection)
    anchor_start = cfg.projection_start == "anchor"
    cap = cfg.max_step * model.neighbour_scale
    with torch.no_grad():
        err = residual(x).norm(dim=1)
    trust = torch.ones(r, dtype=dtype)
    man_res = torch.zeros(r, dtype=dtype)
    active = err > cfg.tol
    it = 0
    for _ in range(cfg.max_iter):
        if not bool(active.any()):
            break
        it += 1
        idx = active.nonzero()[:, 0]
        xa = x[idx].clone().requires_grad_(True)
        e = residual(xa)  # (A, m)
        jac = torch.stack(
            [
                torch.autograd.grad(e[:, k].sum(), xa, retain_graph=True)[0]
                for k in range(e.shape[1])
            ],
            1,
        )  # (A, m, D)
        e = e.detach()
        with torch.no_grad():
            q = model.tangent_basis(xa.detach())  # (A, D, d)
            a = jac @ q  # (A, m, d)
            eye = torch.eye(q.shape[-1], dtype=dtype)
            lhs = a.transpose(1, 2) @ a + cfg.damping * eye
            du = -torch.linalg.solve(lhs, (a.transpose(1, 2) @ e[..., None]))[..., 0]  # (A, d)
            step = (q @ du[..., None])[..., 0] * trust[idx, None]  # (A, D)
            n = step.norm(dim=1, keepdim=True)
            step = step * (cap / n.clamp_min(cap))
            cand = torch.minimum(torch.maximum(xa.detach() + step, lo), hi)
            pr = proj(cand, start=None if anchor_start else xa.detach())
            new = torch.minimum(torch.maximum(pr.points, lo), hi)
            new_err = residual(new).norm(dim=1)
            better = new_err < err[idx]
            acc = idx[better]
            x[acc], err[acc], man_res[acc] = new[better], new_err[better], pr.residual[better]
            trust[acc] = (1.5 * trust[acc]).clamp(max=1.0)
            trust[idx[~better]] *= 0.5
            active = (err > cfg.tol) & (trust > 1e-4)
    with torch.no_grad():
        pos, yaw = swing_pose(kin, x, stance)
        perr = (pos - tgt).norm(dim=1)
        off = (proj(x).points - x).norm(dim=1)  # mRRT's check: projected from the nearest anchor
    return _Fit(
        x=x.numpy().copy(),
        errors=perr.numpy().copy(),
        pos=pos.numpy().copy(),
        yaw=yaw.numpy().copy(),
        off=off.numpy().copy(),
        residual=man_res.numpy().copy(),
        iterations=it,
    )


def _static_check(robot, evaluator, cfg, xs, reached, end_support, static, supports) -> None:
    """Fill ``static`` and ``supports`` (R each) for the reached candidates: placed at q with
    the servos held at q, the evaluator's verdict and the support phase it ends in."""
    if not reached.any():
        return
    ids = np.flatnonzero(reached)
    if not cfg.static_check:
        for i in ids:
            static[i] = "ok"
        return
    own = evaluator is None
    ev = evaluator or RolloutEvaluator(robot)
    try:
        res = ev.evaluate(xs[ids], xs[ids])
    finally:
        if own:
            ev.close()
    for k, i in enumerate(ids):
        supports[i] = str(res.support[k])
        if res.reasons[k] != "ok":
            static[i] = res.reasons[k]
        elif end_support is not None and res.support[k] != end_support:
            static[i] = f"wrong support: {res.support[k]} (the task ends in {end_support})"
        else:
            static[i] = "ok"


def _choose(fit: _Fit, reached, on, static, cfg) -> tuple[int, str, str]:
    """(index, status, message) of the goal among the candidates.

    The least error wins, an error below ``cfg.tol`` counting as ``tol`` (converged starts
    are equally good), and ties go to the one nearest the manifold (least ``off``).
    """
    rank = np.maximum(fit.errors, cfg.tol)

    def pick(ids: np.ndarray) -> int:
        return int(ids[np.lexsort((fit.off[ids], rank[ids]))[0]])

    passing = np.flatnonzero(np.array(static) == "ok")
    if len(passing):
        return pick(passing), "ok", "ok"
    if reached.any():
        why = ", ".join(sorted({static[i] for i in np.flatnonzero(reached)}))
        message = (
            f"unstable: every configuration reaching the target fails the static check ({why})"
        )
        return pick(np.flatnonzero(reached)), "unstable", message
    if on.any():  # the best candidate mRRT would accept
        best = pick(np.flatnonzero(on))
        message = f"unreachable: best error {1e3 * fit.errors[best]:.1f} mm on the manifold"
        if cfg.max_off_manifold is not None:
            message += (
                f" (within {cfg.max_off_manifold:.3g} rad of it; {fit.off[best]:.3g} rad off)"
            )
        return best, "unreachable", message
    best = int(np.argmin(fit.off))
    return (
        best,
        "unreachable",
        (
            f"unreachable: no candidate within {cfg.max_off_manifold:.3g} rad of the manifold; "
            f"the nearest is {fit.off[best]:.3g} rad off with error {1e3 * fit.errors[best]:.1f} mm"
        ),
    )


class TaskSpaceGoal(Goal):
    """A goal region in task space (a :class:`planners.Goal`, like OMPL's GoalRegion): every
    configuration whose swing sole lies within ``tolerance`` of the target.

    ``distance`` is in metres of foot error, not radians, whatever the planner's space;
    ``sample`` draws one of the goal configurations the solver found and checked (on the
    manifold, statically stable, in the task's support phase), so the planner's goal bias grows
    the tree toward configurations that reach the target. Its :meth:`configuration` is the
    first sample, the solved goal: a planner connects the vertex that meets the tolerance to
    it, so a path ends on the solved goal itself.

    Args:
        robot: a robot with feet (:class:`robots.sim.Robot`).
        target: (3,) swing-sole target in the stance frame [m].
        samples: (S, dim) goal configurations to sample from [rad].
        tolerance: foot error under which a configuration satisfies the goal [m].
        stance: the stance foot, "l" or "r".
        kinematics: optional :class:`Kinematics` to reuse.
        accept: optional extra acceptance ``accept(q: (dim,) ndarray) -> bool``.
        end_support: the support phase the edge into the goal must end in, as its rollout
            reports it (:class:`robots.sim.EndSupport`), or None (any).
    """

    def __init__(
        self,
        robot: Robot,
        target,
        samples,
        tolerance: float = 3e-3,
        stance: str = "r",
        kinematics: Kinematics | None = None,
        accept=None,
        end_support: str | None = None,
    ) -> None:
        if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
            raise InvalidConfigurationError(
                f"tolerance must be a number > 0 [m]; got {tolerance!r}"
            )
        check_stance(robot, stance)
        super().__init__(tolerance)
        self.kinematics = kinematics or Kinematics(robot)
        self.target = torch.tensor(np.asarray(target, dtype=float), dtype=self.kinematics.dtype)
        if self.target.shape != (3,):
            raise InvalidConfigurationError(f"target must have shape (3,); got {self.target.shape}")
        self.samples = np.asarray(robot.check(np.atleast_2d(samples), "samples"), dtype=float)
        self.stance = stance
        self._accept = accept
        self._arrival = None if end_support is None else EndSupport(end_support)

    @classmethod
    def from_result(
        cls,
        robot: Robot,
        result: TaskGoalResult,
        target=None,
        tolerance: float | None = None,
        kinematics: Kinematics | None = None,
        stance: str | None = None,
    ) -> TaskSpaceGoal:
        """The goal region of a solved target: samples are the candidates that passed (the
        solved goal first, once); tolerance defaults to the larger of 3 mm and the solved
        error; the target, the end support and the stance foot default to the result's.

        Raises:
            UnreachableGoalError, UnstableGoalError: the result's status is not "ok".
            InvalidConfigurationError: ``stance`` differs from the foot the result was solved
                for (its target would be read in the other foot's frame).
        """
        result.raise_for_status()
        if stance is not None and result.stance is not None and stance != result.stance:
            raise InvalidConfigurationError(
                f"stance {stance!r} differs from the result's {result.stance!r}: its target is "
                "relative to that foot"
            )
        stance = stance or result.stance or "r"
        ok = [i for i, s in enumerate(result.candidate_static) if s == "ok"]
        others = [c for c in result.candidates[ok] if not np.array_equal(c, result.q)]
        samples = np.concatenate([result.q[None], *([np.stack(others)] if others else [])])
        tol = max(3e-3, result.error) if tolerance is None else tolerance
        target = result.target if target is None else target
        if target is None:
            raise InvalidConfigurationError("the result keeps no target: give one")
        return cls(robot, target, samples, tol, stance, kinematics,
                   end_support=result.end_support)  # fmt: skip

    def foot_errors(self, q) -> np.ndarray:
        """Foot errors |p(q) - target| of (B, dim) or (dim,) configurations: (B,) [m]."""
        q = torch.as_tensor(np.asarray(q, dtype=float), dtype=self.kinematics.dtype)
        with torch.no_grad():
            pos, _ = swing_pose(self.kinematics, q.reshape(-1, q.shape[-1]), self.stance)
        return (pos - self.target).norm(dim=1).numpy()

    def distance(self, q, space=None) -> float:
        """Foot error of one (dim,) configuration [m] (the planner's space is not used)."""
        return float(self.foot_errors(q)[0])

    def accept(self, q) -> bool:
        return True if self._accept is None else bool(self._accept(q))

    def check_arrival(self, evaluation) -> str:
        return "ok" if self._arrival is None else self._arrival(evaluation)

    def configuration(self) -> np.ndarray:
        """(dim,) the solved goal (the first sample) [rad]."""
        return self.samples[0].copy()

    def sample(self, rng) -> np.ndarray:
        """One goal configuration (dim,) [rad], drawn uniformly from the samples with the
        planner's random stream."""
        i = min(int(rng.random() * len(self.samples)), len(self.samples) - 1)
        return self.samples[i].copy()


__all__ = [
    "MANIFOLD_MARGIN",
    "MRRT_MANIFOLD_TOLERANCE",
    "TaskSpaceGoal",
    "TaskGoalConfig",
    "TaskGoalResult",
    "UnreachableGoalError",
    "UnstableGoalError",
    "solve_task_goal",
    "swing_pose",
]
