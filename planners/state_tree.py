"""Stateful tree planners (cRRT-state, mRRT-state): every vertex keeps the physical state its
parent's segment reached, so a found path *is* the executed motion.

The quasi-static planners (:class:`planners.RRT`, :class:`planners.ManifoldRRT`) judge each
edge from a fresh static placement and keep only configurations. Here an expansion runs from
the parent's stored state (positions, velocities, actuator and solver state: whatever the
evaluator keeps) for one segment, and the child is the state it reached: no re-placement, no
settling. Replaying a path's targets from the root state reproduces its vertex states exactly
(the evaluator's determinism is the only thing that guarantee rests on).

The planner knows nothing of physics. It talks to two robot-side objects:

- a :class:`StatefulEvaluator`: ``expand(parent_state, q_target) -> Expansion`` (one segment
  from a state toward a configuration target), ``configuration(state)`` (D,) and
  ``velocity(state)`` (D,);
- a :class:`StateGoal`: ``target`` (D,) the configuration the goal bias aims at (with
  ``target_velocity`` for a phase-space planner) and ``assess(state) -> GoalAssessment``;
  optionally ``target_for(state) -> (D,) or None``, the goal bias's target from a given state
  (``StateTreeConfig.goal_steering``).

Vertices live in a *feature space*: the configuration q (cRRT-state) or the phase point
(q, tau * qdot) (mRRT-state with a velocity-augmented manifold), tau the time scale
[s] that gives both halves units of radians. The nearest vertex is the one of least Euclidean
feature distance; a step moves ``step_size`` along the straight line toward the sample in
feature space (mRRT-state then projects the step onto the learned manifold) and its
configuration part is the segment's target.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch

from .exceptions import InvalidConfigError, InvalidProblemError
from .metrics import smoothness_nrmse
from .result import PlanMetrics, PlanResult, PlanStatus
from .stream import RandomStream


@dataclass(frozen=True)
class Expansion:
    """One segment simulated from a parent state.

    Attributes:
        valid: the segment passed every threshold of the evaluator.
        state: the state reached at the segment's end (opaque to the planner; for MuJoCo a
            float64 vector), or None for a rejected input.
        reason: "ok" or why it failed.
        segment: what the evaluator wants to keep of the segment (e.g. its per-step commands).
    """

    valid: bool
    state: Any
    reason: str
    segment: Any = None


@runtime_checkable
class StatefulEvaluator(Protocol):
    """Simulates one segment from a stored state (see the module docstring)."""

    segment_time: float
    """Duration of one expansion [s]."""

    def expand(self, parent_state, q_target: np.ndarray) -> Expansion:
        """One segment from ``parent_state`` toward the configuration ``q_target`` (D,) [rad]."""
        ...

    def configuration(self, state) -> np.ndarray:
        """(D,) the planning configuration of a state [rad]."""
        ...

    def velocity(self, state) -> np.ndarray:
        """(D,) the planning joints' velocities of a state [rad/s]."""
        ...


@dataclass(frozen=True)
class GoalAssessment:
    """A goal's verdict on one state.

    Attributes:
        distance: how far the state is from the goal, in the goal's units (a configuration
            distance [rad], a foot placement error [m], ...).
        reached: the state satisfies the goal (within tolerance and every extra check passed).
        reason: "ok", "not within tolerance", or the extra check that failed.
        seconds: time spent in extra checks (e.g. a physics hold) [s].
        samples: physics evaluations the assessment ran (counted with the planner's samples).
    """

    distance: float
    reached: bool
    reason: str = "ok"
    seconds: float = 0.0
    samples: int = 0


@runtime_checkable
class StateGoal(Protocol):
    """What a stateful planner must reach."""

    target: np.ndarray
    """(D,) configuration the goal bias steers toward [rad]."""

    def assess(self, state) -> GoalAssessment:
        """The verdict on a vertex's state."""
        ...


@dataclass(frozen=True)
class StateTreeConfig:
    """Settings of :class:`StateTreePlanner`.

    Attributes:
        step_size: length of one step in feature space (configuration [rad], or phase
            (q, tau qdot) [rad]).
        goal_bias: probability of steering toward the goal's target instead of a sample.
        max_iterations: loop iterations (each draws one sample).
        max_samples: evaluated expansions, or None (only the iteration budget).
        seed: seed of the random stream, in [0, 2**63).
        max_time_s: wall-time budget [s], or None.
        velocity_scale: tau [s]: features are (q, tau qdot); None: features are q alone.
        velocity_box: (D,) half-width of the box that velocity samples are drawn from
            [rad/s] (phase features only; None: 0, i.e. samples at rest).
        sampling: "box" (uniform in the box) or "manifold" (a random training point of the
            manifold moved by Gaussian noise in its tangent plane, then projected).
        sampling_noise: standard deviation of that tangent noise [feature units].
        connect_radius: after a valid expansion whose configuration lies within this distance
            of the goal's target [rad], one more segment is tried straight toward the target
            (counted as a sample; the quasi-static planners' goal connection, one segment
            long); None: never.
        flow_time: phase features only: the segment's target is the step's configuration
            moved on by its own velocity half over this time, q + (tau qdot / tau) flow_time
            [s] (the segment time: the robot is sent where the manifold's demonstrated velocity
            carries the stepped phase point); None: the step's configuration itself.
        project_goal_steps: with a manifold, also project (and carry on by the flow) the
            steps toward the goal point; False: a goal-biased step is the straight step
            toward the goal's configuration (the goal lies on the manifold, the chord near it).
        goal_nearest: which vertex a goal-biased iteration steps from: "features" (the
            nearest to the goal point in feature space) or "goal" (the one the goal's own
            distance rates closest, among those not yet stepped toward the goal: for a goal
            in the world, such as a foot placement, the feature space knows nothing of).
        flow_bias: with a manifold and ``flow_time``: probability of a flow iteration, which
            takes the vertex the goal rates closest (among those not yet flowed from),
            projects its own phase point and sends it on by the flow: it follows the
            demonstrations' velocity field from the most promising state.
        goal_steering: where the goal has a ``target_for(state) -> (D,) or None`` method (a
            goal in the world, whose configuration depends on where the robot is: e.g. the leg
            IK that lands a swing foot on its placement), a goal-biased step from a vertex
            aims at that vertex's own target (with the goal's ``target_velocity`` in phase
            features), not at :attr:`StateGoal.target` (the fallback where it answers None);
            it is stepped as any goal-biased step. False: always :attr:`StateGoal.target`.
    """

    step_size: float = 0.1
    goal_bias: float = 0.1
    max_iterations: int = 2000
    max_samples: int | None = None
    seed: int = 0
    max_time_s: float | None = None
    velocity_scale: float | None = None
    velocity_box: tuple[float, ...] | None = None
    sampling: str = "box"
    sampling_noise: float = 0.05
    connect_radius: float | None = None
    flow_time: float | None = None
    project_goal_steps: bool = True
    goal_nearest: str = "features"
    flow_bias: float = 0.0
    goal_steering: bool = True

    def __post_init__(self) -> None:
        for name in ("step_size", "sampling_noise"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidConfigError(f"{name} must be a finite number > 0; got {v!r}")
            if v <= 0:
                raise InvalidConfigError(f"{name} must be a finite number > 0; got {v!r}")
        gb = self.goal_bias
        if isinstance(gb, bool) or not isinstance(gb, int | float) or not 0 <= gb <= 1:
            raise InvalidConfigError(f"goal_bias must be in [0, 1]; got {gb!r}")
        for name in ("max_iterations", "max_samples"):
            v = getattr(self, name)
            if v is None and name == "max_samples":
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidConfigError(f"{name} must be an integer >= 1; got {v!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise InvalidConfigError(f"seed must be an integer in [0, 2**63); got {self.seed!r}")
        if not 0 <= self.seed < 2**63:
            raise InvalidConfigError(f"seed must be an integer in [0, 2**63); got {self.seed!r}")
        for name in ("max_time_s", "velocity_scale", "connect_radius", "flow_time"):
            v = getattr(self, name)
            if v is not None and (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not math.isfinite(v)
                or v <= 0
            ):
                raise InvalidConfigError(f"{name} must be None or a finite number > 0; got {v!r}")
        fb = self.flow_bias
        if isinstance(fb, bool) or not isinstance(fb, int | float) or not 0 <= fb <= 1:
            raise InvalidConfigError(f"flow_bias must be in [0, 1]; got {fb!r}")
        if not isinstance(self.goal_steering, bool):
            raise InvalidConfigError(f"goal_steering must be True or False; got "
                                     f"{self.goal_steering!r}")  # fmt: skip
        if self.goal_nearest not in ("features", "goal"):
            raise InvalidConfigError(
                f"goal_nearest must be 'features' or 'goal'; got {self.goal_nearest!r}"
            )
        if self.sampling not in ("box", "manifold"):
            raise InvalidConfigError(f"sampling must be 'box' or 'manifold'; got {self.sampling!r}")
        if self.velocity_box is not None:
            vb = np.asarray(self.velocity_box, dtype=float)
            if vb.ndim != 1 or not np.isfinite(vb).all() or (vb < 0).any():
                raise InvalidConfigError(
                    f"velocity_box must be finite non-negative numbers; got {self.velocity_box!r}"
                )


@dataclass
class StatePlanResult(PlanResult):
    """A :class:`PlanResult` whose path carries its physics.

    Attributes (beyond :class:`PlanResult`, whose ``path`` is the (T, D) reached
    configurations and ``vertices`` the tree's):
        states: T states of the path's vertices, the root first (the evaluator's objects).
        targets: (T - 1, D) the configuration target of each path segment [rad].
        segments: T - 1 objects, the evaluator's ``Expansion.segment`` of each path segment
            (for MuJoCo: the per-step servo commands, which :meth:`replay` needs).
        segment_time: duration of one segment [s].
        goal_reason: the goal's verdict on the path's last vertex.
    """

    states: list = field(default_factory=list)
    targets: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    segments: list = field(default_factory=list)
    segment_time: float = 0.0
    goal_reason: str = ""

    @property
    def motion_duration(self) -> float:
        """Duration of the path as a motion: segments times the segment time [s]."""
        return len(self.targets) * self.segment_time


class StateTreePlanner:
    """RRT over physical states (see the module docstring).

    Each iteration: a sample (the goal's point with probability ``goal_bias``, as it is; else a
    box or manifold sample, with a manifold projected: a failed projection is counted and
    skipped);
    the vertex of least feature distance; a step of ``step_size`` toward the sample (projected
    onto the manifold where there is one; a configuration outside the box is an invalid
    sample; a segment already tried from that vertex is skipped and counted degenerate: it
    would give the same child); one segment from that vertex's state toward the step's
    configuration; a valid child is added with the state it reached and its features; the
    goal assesses it. With ``flow_bias``, some iterations are flow iterations instead (see
    :class:`StateTreeConfig`).

    Args:
        start_state: the root's state (e.g. :meth:`robots.sim.StatefulRollout.root_state`).
        goal: what to reach.
        lower, upper: (D,) the configuration box samples are drawn from [rad].
        evaluator: simulates the segments.
        config: the settings.
        manifold: a :class:`~planners.space.ManifoldSpace` in feature space (mRRT-state), or
            None (cRRT-state).
        stream: the random stream (default ``RandomStream(config.seed)``).
        name: the planner's name in results.

    Raises:
        InvalidProblemError: a box of another size than the evaluator's configuration, or a
            manifold of another ambient dimension than the features.
        InvalidConfigError: an evaluator or goal without the contract's methods.
    """

    def __init__(
        self,
        start_state,
        goal: StateGoal,
        lower,
        upper,
        evaluator: StatefulEvaluator,
        config: StateTreeConfig | None = None,
        manifold=None,
        stream: RandomStream | None = None,
        name: str = "cRRT-state",
    ) -> None:
        for meth in ("expand", "configuration", "velocity"):
            if not callable(getattr(evaluator, meth, None)):
                raise InvalidConfigError(
                    f"evaluator must have a {meth}() method; got {type(evaluator).__name__}"
                )
        if not callable(getattr(goal, "assess", None)):
            raise InvalidConfigError(
                f"goal must have an assess() method; got {type(goal).__name__}"
            )
        self.config = cfg = config or StateTreeConfig()
        self.evaluator, self.goal, self.manifold, self.name = evaluator, goal, manifold, name
        q0 = np.asarray(evaluator.configuration(start_state), dtype=np.float64)
        self._dim = d = len(q0)
        self._lower = np.asarray(lower, dtype=np.float64)
        self._upper = np.asarray(upper, dtype=np.float64)
        if self._lower.shape != (d,) or self._upper.shape != (d,):
            raise InvalidProblemError(
                f"lower and upper must have shape ({d},); got {self._lower.shape}, "
                f"{self._upper.shape}"
            )
        if (
            not (np.isfinite(self._lower).all() and np.isfinite(self._upper).all())
            or (self._upper <= self._lower).any()
        ):
            raise InvalidProblemError("lower and upper must be finite with lower < upper")
        gt = np.asarray(goal.target, dtype=np.float64)
        if gt.shape != (d,) or not np.isfinite(gt).all():
            raise InvalidProblemError(f"goal.target must be a finite ({d},) vector; got {gt.shape}")
        self._phase = cfg.velocity_scale is not None
        self._fdim = 2 * d if self._phase else d
        if cfg.velocity_box is not None and len(cfg.velocity_box) != d:
            raise InvalidConfigError(f"velocity_box must have D={d} entries")
        self._vbox = np.zeros(d) if cfg.velocity_box is None else np.asarray(cfg.velocity_box)
        if manifold is not None:
            amb = manifold.anchors.shape[1]
            if amb != self._fdim:
                raise InvalidProblemError(
                    f"the manifold has D={amb} but the planner's features have {self._fdim}"
                )
        elif cfg.sampling == "manifold":
            raise InvalidConfigError("sampling='manifold' needs a manifold")
        if cfg.flow_time is not None and not self._phase:
            raise InvalidConfigError("flow_time needs phase features (velocity_scale)")
        self.start_state = start_state
        self.stream = RandomStream(cfg.seed) if stream is None else stream
        self.clear()

    def clear(self) -> None:
        """Restart the random stream: the next :meth:`solve` repeats the first exactly."""
        self.stream.reset()

    def features(self, state) -> np.ndarray:
        """(F,) a state's point in feature space: q, or (q, tau qdot)."""
        q = np.asarray(self.evaluator.configuration(state), dtype=np.float64)
        if not self._phase:
            return q
        v = np.asarray(self.evaluator.velocity(state), dtype=np.float64)
        return np.concatenate([q, self.config.velocity_scale * v])

    def _goal_point(self, q=None) -> np.ndarray:
        q = np.asarray(self.goal.target if q is None else q, dtype=np.float64)
        if not self._phase:
            return q.copy()
        v = np.asarray(getattr(self.goal, "target_velocity", np.zeros(self._dim)), float)
        return np.concatenate([q, self.config.velocity_scale * v])

    def _sample(self) -> np.ndarray:
        s, d = self.stream, self._dim
        if self.config.sampling == "manifold":
            anchors = self.manifold.anchors
            a = anchors[min(int(s.random() * len(anchors)), len(anchors) - 1)]
            basis = self.manifold.tangent_basis(a)
            return a + basis @ (self.config.sampling_noise * s.normal(basis.shape[1]))
        q = self._lower + s.uniform(d) * (self._upper - self._lower)
        if not self._phase:
            return q
        v = (2 * s.uniform(d) - 1) * self._vbox
        return np.concatenate([q, self.config.velocity_scale * v])

    def solve(self) -> StatePlanResult:
        """Grow the tree until a vertex satisfies the goal or a budget runs out."""
        cfg, ev, goal = self.config, self.evaluator, self.goal
        t0 = time.perf_counter()
        deadline = None if cfg.max_time_s is None else t0 + cfg.max_time_s
        states = [self.start_state]
        feats = [self.features(self.start_state)]
        parents, targets, segs = [-1], [np.full(self._dim, np.nan)], [None]
        fmat = np.empty((256, self._fdim))
        fmat[0] = feats[0]
        n_samples = n_invalid = n_proj_fail = n_degen = iters = 0
        eval_time = 0.0
        reasons: Counter = Counter()
        tried: set = set()
        status = PlanStatus.ITERATION_LIMIT
        end, goal_reason = "not reached", "not within tolerance"

        a0 = goal.assess(self.start_state)
        eval_time += a0.seconds
        n_samples += a0.samples
        best, best_d = 0, a0.distance
        gdist = np.full(len(fmat), np.inf)
        goal_tried = np.zeros(len(fmat), dtype=bool)
        flow_tried = np.zeros(len(fmat), dtype=bool)
        flowing = (
            cfg.flow_bias > 0
            and self.manifold is not None
            and self._phase
            and cfg.flow_time is not None
        )
        gdist[0] = a0.distance
        steer = getattr(goal, "target_for", None) if cfg.goal_steering else None
        if a0.reached:
            status, end, goal_reason = PlanStatus.SUCCESS, "within tolerance", a0.reason
        while status is not PlanStatus.SUCCESS and iters < cfg.max_iterations:
            if cfg.max_samples is not None and n_samples >= cfg.max_samples:
                status = PlanStatus.SAMPLE_LIMIT
                break
            if deadline is not None and time.perf_counter() > deadline:
                status = PlanStatus.TIME_LIMIT
                break
            iters += 1
            n = len(states)
            if flowing and self.stream.random() < cfg.flow_bias:
                open_d = np.where(flow_tried[:n], np.inf, gdist[:n])
                near = int(np.argmin(open_d))
                if not np.isfinite(open_d[near]):
                    n_degen += 1
                    continue
                flow_tried[near] = True
                x_new, ok = self.manifold.project(fmat[near].copy())
                if not ok:
                    n_proj_fail += 1
                    continue
                q_t = x_new[: self._dim] + x_new[self._dim :] * (cfg.flow_time / cfg.velocity_scale)
            else:
                toward_goal = self.stream.random() < cfg.goal_bias
                x = self._goal_point() if toward_goal else self._sample()
                if self.manifold is not None and not toward_goal:  # the goal point is what it is
                    x, ok = self.manifold.project(x)
                    if not ok:
                        n_proj_fail += 1
                        continue
                diff = fmat[:n] - x
                dist2 = np.einsum("ij,ij->i", diff, diff)
                if toward_goal and cfg.goal_nearest == "goal":
                    open_d = np.where(goal_tried[:n], np.inf, gdist[:n])
                    near = int(np.argmin(open_d))
                    if not np.isfinite(open_d[near]):
                        n_degen += 1
                        continue
                    goal_tried[near] = True
                else:
                    near = int(np.argmin(dist2))
                dist = math.sqrt(float(dist2[near]))
                if toward_goal and steer is not None:  # the goal's target from this state
                    q_goal = steer(states[near])
                    if q_goal is not None:
                        q_goal = np.asarray(q_goal, dtype=np.float64)
                        if q_goal.shape != (self._dim,) or not np.isfinite(q_goal).all():
                            raise InvalidProblemError(
                                f"goal.target_for must return None or a finite "
                                f"({self._dim},) vector; got shape {q_goal.shape}"
                            )
                        x = self._goal_point(q_goal)
                        dist = float(np.linalg.norm(x - fmat[near]))
                if dist <= 1e-12:
                    n_degen += 1
                    continue
                x_new = fmat[near] + (x - fmat[near]) * min(1.0, cfg.step_size / dist)
                straight = toward_goal and not cfg.project_goal_steps
                if self.manifold is not None and not straight:
                    x_new, ok = self.manifold.project(x_new)
                    if not ok:
                        n_proj_fail += 1
                        continue
                q_t = x_new[: self._dim].copy()
                if self._phase and cfg.flow_time is not None and not straight:
                    q_t += x_new[self._dim :] * (cfg.flow_time / cfg.velocity_scale)
            key = (near, q_t.tobytes())
            if key in tried:  # the same segment from the same state: the same child again
                n_degen += 1
                continue
            tried.add(key)
            n_samples += 1
            if bool(((q_t < self._lower) | (q_t > self._upper)).any()):
                n_invalid += 1
                reasons["outside bounds"] += 1
                continue
            parent = near
            for attempt in range(2):  # the expansion, then possibly one connection
                te = time.perf_counter()
                exp = ev.expand(states[parent], q_t.copy())
                eval_time += time.perf_counter() - te
                if not exp.valid:
                    n_invalid += 1
                    reasons[exp.reason if attempt == 0 else f"connection: {exp.reason}"] += 1
                    break
                n = len(states)
                states.append(exp.state)
                f = self.features(exp.state)
                if n == len(fmat):
                    fmat = np.concatenate([fmat, np.empty_like(fmat)])
                    gdist = np.concatenate([gdist, np.full(len(gdist), np.inf)])
                    goal_tried = np.concatenate([goal_tried, np.zeros(len(goal_tried), bool)])
                    flow_tried = np.concatenate([flow_tried, np.zeros(len(flow_tried), bool)])
                fmat[n] = f
                parents.append(parent)
                targets.append(q_t)
                segs.append(exp.segment)
                a = goal.assess(exp.state)
                gdist[n] = a.distance
                eval_time += a.seconds
                n_samples += a.samples
                if a.distance < best_d:
                    best, best_d = n, a.distance
                if a.reached:
                    best, best_d, goal_reason = n, a.distance, a.reason
                    status, end = PlanStatus.SUCCESS, "within tolerance"
                    break
                if a.reason != "not within tolerance":
                    reasons[f"goal: {a.reason}"] += 1
                gq = np.asarray(goal.target, dtype=np.float64)
                r = cfg.connect_radius
                if attempt or r is None or float(np.linalg.norm(f[: self._dim] - gq)) > r:
                    break
                parent, q_t = n, gq.copy()
                tried.add((parent, q_t.tobytes()))
                n_samples += 1
        idx = [best]
        while parents[idx[-1]] >= 0:
            idx.append(parents[idx[-1]])
        idx = idx[::-1]
        qs = np.stack([ev.configuration(states[i]) for i in range(len(states))]).astype(np.float64)
        path = torch.from_numpy(qs[idx].copy())
        metrics = PlanMetrics(
            path_length=len(idx),
            n_samples=n_samples,
            tree_size=len(states),
            n_invalid=n_invalid,
            smoothness=smoothness_nrmse(path),
            iterations=iters,
            n_projection_failures=n_proj_fail,
            n_degenerate=n_degen,
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=eval_time,
        )
        return StatePlanResult(
            status=status,
            path=path,
            vertices=torch.from_numpy(qs),
            parents=torch.tensor(parents, dtype=torch.long),
            goal_distance=float(best_d),
            metrics=metrics,
            invalid_reasons=reasons,
            planner=self.name,
            end=end,
            states=[states[i] for i in idx],
            targets=np.stack([targets[i] for i in idx[1:]])
            if len(idx) > 1
            else np.empty((0, self._dim)),
            segments=[segs[i] for i in idx[1:]],
            segment_time=float(ev.segment_time),
            goal_reason=goal_reason if status is PlanStatus.SUCCESS else "not reached",
        )


__all__ = [
    "Expansion",
    "StatefulEvaluator",
    "GoalAssessment",
    "StateGoal",
    "StateTreeConfig",
    "StatePlanResult",
    "StateTreePlanner",
]
