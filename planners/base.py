"""The tree-planner loop shared by cRRT and mRRT: sample, nearest, steer, evaluate, add, stop."""

from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np
import torch

from .config import RRTConfig
from .evaluation import Evaluator, evaluate_guarded
from .exceptions import InvalidConfigError, InvalidProblemError
from .metrics import smoothness_nrmse
from .problem import PlanningProblem
from .result import PlanMetrics, PlanResult, PlanStatus
from .space import Space
from .stream import RandomStream


class TreePlanner:
    """A single-tree RRT over a problem, judged by an evaluator, in a :class:`Space`.

    Life cycle as in OMPL: construct (validated), :meth:`solve` (runs until the goal is
    satisfied or a budget is spent; never raises for expected failures), :meth:`clear` (restart
    the random stream, so the next solve repeats the first; no tree is kept between solves).

    Each iteration: a random point (the goal's :meth:`~planners.Goal.sample` with probability
    ``goal_bias``, else :meth:`_random_point`); the space's target for it (mRRT projects it);
    the space's nearest vertex and a step toward the target; the evaluation of the expansion;
    the goal test of a new vertex. The loop works on float64 NumPy arrays; the evaluator and
    the goal get copies, so they can never change the tree.

    How a path ends: a vertex that passes the goal test is connected to the goal's own
    configuration (:meth:`planners.Goal.configuration`, where the goal has one) by steps of
    the space (cRRT: a straight segment; mRRT: along the geodesic, the last step landing on
    the goal itself), each judged by the evaluator like any expansion; the edge that arrives
    must also pass :meth:`planners.Goal.check_arrival`. If any of them fails the connection is
    dropped (its vertices are not kept) and the search goes on. A found path's last vertex is
    then the goal configuration: bit for bit where a step lands on it, within
    ``DEGENERATE_RTOL`` steps where the tree had already reached it. ``PlanResult.end`` says
    how the path ended.

    Subclasses set ``self.space`` before calling ``__init__`` and may override
    :meth:`_random_point`.

    Args:
        problem: the problem.
        evaluator: judges each expansion.
        config: the settings.
        stream: the random stream; default ``RandomStream(config.seed)``. Pass a
            :class:`~planners.RecordedStream` to replay another run's numbers.
    """

    name = "tree"
    space: Space

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        config: RRTConfig,
        stream: RandomStream | None = None,
    ) -> None:
        if not isinstance(problem, PlanningProblem):
            raise InvalidProblemError(
                f"problem must be a PlanningProblem; got {type(problem).__name__}"
            )
        if not callable(getattr(evaluator, "evaluate", None)):
            raise InvalidConfigError(
                "evaluator must have an evaluate(q_from, q_to) method; "
                f"got {type(evaluator).__name__}"
            )
        if config.weights is not None and len(config.weights) != problem.dim:
            raise InvalidConfigError(
                f"weights must have D={problem.dim} entries; got {len(config.weights)}"
            )
        if stream is not None and not isinstance(stream, RandomStream):
            raise InvalidConfigError(f"stream must be a RandomStream; got {type(stream).__name__}")
        self.problem = problem
        self.evaluator = evaluator
        self.config = config
        self.stream = RandomStream(config.seed) if stream is None else stream
        self._lower = problem.lower.numpy()
        self._span = (problem.upper - problem.lower).numpy()
        self._upper = problem.upper.numpy()
        self.clear()

    def clear(self) -> None:
        """Restart the random stream: the next :meth:`solve` repeats the first exactly."""
        self.stream.reset()

    def _random_point(self) -> np.ndarray:
        """A uniform point (D,) in the problem's box."""
        return self._lower + self.stream.uniform(self.problem.dim) * self._span

    def solve(self) -> PlanResult:
        """Grow the tree until the goal is reached or a budget runs out.

        Returns:
            A :class:`PlanResult`; ``status`` says whether the goal was reached.
        """
        cfg, p, space, goal = self.config, self.problem, self.space, self.problem.goal
        t0 = time.perf_counter()
        tol, dx, bias = goal.tolerance, cfg.step_size, cfg.goal_bias
        tiny = DEGENERATE_RTOL * min(dx, float(self._span.max()))  # a step of 1e9 is no scale
        deadline = None if cfg.max_time_s is None else t0 + cfg.max_time_s
        cap = 256
        verts = np.empty((cap, p.dim))
        parents: list[int] = [-1]
        verts[0] = p.start.numpy()
        n = 1
        start = verts[0].copy()  # the goal's own copy
        best, best_lb = 0, goal.lower_bound(start, space)
        n_samples = n_invalid = n_proj_fail = n_degen = iters = 0
        n_conn = n_conn_fail = 0
        eval_time = 0.0
        reasons: Counter = Counter()
        lower, upper = self._lower, self._upper
        goal_q = goal.configuration()
        status = PlanStatus.ITERATION_LIMIT
        end = "not reached"

        def arrive(i: int, arrived_by=None) -> bool:
            """Connect vertex i (added by the evaluation ``arrived_by``, None for the start) to
            the goal configuration; True (the path ends there) or False (the connection is
            dropped and counted)."""
            nonlocal verts, cap, n, best, end, n_samples, n_invalid, eval_time
            nonlocal n_conn, n_conn_fail
            if goal_q is None:  # a goal region without a configuration: the vertex is the end
                best, end = i, "within tolerance"
                return True
            n_conn += 1
            conn = _Connection(self, verts[i], goal_q, dx, tiny)
            ok = conn.run(lower, upper, arrived_by)
            n_samples += conn.n_evaluated
            eval_time += conn.seconds
            if not ok:
                n_conn_fail += 1
                end = "connection failed"
                if conn.judged_invalid:
                    n_invalid += 1
                reasons[f"goal connection: {conn.reason}"] += 1
                return False
            parent = i
            for q in conn.vertices:
                if n == cap:
                    cap *= 2
                    verts = np.concatenate([verts, np.empty_like(verts)])
                verts[n] = q
                parents.append(parent)
                parent = n
                n += 1
            best, end = parent, "connected"
            return True

        if best_lb <= tol and goal.distance(start, space) <= tol and goal.accept(start):
            if arrive(0):
                status = PlanStatus.SUCCESS
        while status is not PlanStatus.SUCCESS and iters < cfg.max_iterations:
            if cfg.max_samples is not None and n_samples >= cfg.max_samples:
                status = PlanStatus.SAMPLE_LIMIT
                break
            if deadline is not None and time.perf_counter() > deadline:
                status = PlanStatus.TIME_LIMIT
                break
            iters += 1
            if self.stream.random() < bias:
                q_rand = np.asarray(goal.sample(self.stream), dtype=np.float64)
            else:
                q_rand = self._random_point()
            target = space.target(q_rand)
            if target is None:
                n_proj_fail += 1
                continue
            nodes = verts[:n]
            near = space.nearest(target, nodes)
            q_new = space.steer(near, nodes, target, dx)
            q_near = verts[near.index]
            if float(np.abs(q_new - q_near).max()) <= tiny:
                n_degen += 1
                continue
            n_samples += 1
            if bool(((q_new < lower) | (q_new > upper)).any()):
                n_invalid += 1
                reasons["outside bounds"] += 1
                continue
            ev = evaluate_guarded(  # copies: the evaluator cannot write into the tree
                self.evaluator,
                torch.from_numpy(q_near[None].copy()),
                torch.from_numpy(q_new[None].copy()),
            )
            eval_time += ev.seconds
            if not bool(ev.valid[0]):
                n_invalid += 1
                reasons[ev.reasons[0]] += 1
                continue
            if n == cap:
                cap *= 2
                verts = np.concatenate([verts, np.empty_like(verts)])
            verts[n] = q_new
            parents.append(near.index)
            n += 1
            qg = q_new.copy()  # the goal's own copy
            # the bound itself only where its estimate may beat the best or meet the tolerance
            if goal.screen(qg, space) <= max(best_lb, tol) * (1 + SCREEN_RTOL):
                lb = goal.lower_bound(qg, space)
                if lb < best_lb:
                    best, best_lb = n - 1, lb
                if lb <= tol and goal.distance(qg, space) <= tol and goal.accept(qg):
                    if arrive(n - 1, ev):
                        status = PlanStatus.SUCCESS
        path_idx = [best]
        while parents[path_idx[-1]] >= 0:
            path_idx.append(parents[path_idx[-1]])
        vertices = torch.from_numpy(verts[:n].copy())
        path = vertices[torch.tensor(path_idx[::-1])]
        metrics = PlanMetrics(
            path_length=len(path),
            n_samples=n_samples,
            tree_size=n,
            n_invalid=n_invalid,
            smoothness=smoothness_nrmse(path),
            iterations=iters,
            n_projection_failures=n_proj_fail,
            n_degenerate=n_degen,
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=eval_time,
            n_connections=n_conn,
            n_connection_failures=n_conn_fail,
        )
        return PlanResult(
            status=status,
            path=path,
            vertices=vertices,
            parents=torch.tensor(parents, dtype=torch.long),
            goal_distance=goal.distance(verts[best].copy(), space),
            metrics=metrics,
            invalid_reasons=reasons,
            planner=self.name,
            end=end,
        )


class _Connection:
    """The steps from a vertex that passed the goal test to the goal configuration.

    Each step is the space's own (nearest + steer toward the goal from the last point, so on
    mRRT it walks the geodesic); a step within ``dx`` of the goal lands on the goal itself.
    Every step is bounds-checked and evaluated; the last one must also pass the goal's
    :meth:`~planners.Goal.check_arrival`. A vertex that already is the goal adds no step:
    the edge that added it is the arrival (the start, added by none, gets one hold evaluated,
    itself to itself).

    Args:
        planner: the planner (its space, evaluator and goal).
        q_from: (D,) the vertex.
        goal_q: (D,) the goal configuration.
        dx: step size [configuration units].
        tiny: a step shorter than this (largest coordinate change) is no step.
    """

    MAX_STEP_FACTOR = 2
    """At most ``MAX_STEP_FACTOR * ceil(d / dx) + 1`` steps for a first distance d: a walk
    that needs more is not converging ("no progress")."""

    def __init__(self, planner: TreePlanner, q_from, goal_q, dx: float, tiny: float) -> None:
        self.planner, self.q_from, self.goal_q = planner, q_from.copy(), goal_q
        self.dx, self.tiny = dx, tiny
        self.vertices: list[np.ndarray] = []
        self.n_evaluated = 0
        self.seconds = 0.0
        self.reason = "ok"
        self.judged_invalid = False

    def _evaluate(self, a: np.ndarray, b: np.ndarray):
        ev = evaluate_guarded(
            self.planner.evaluator,
            torch.from_numpy(a[None].copy()),
            torch.from_numpy(b[None].copy()),
        )
        self.n_evaluated += 1
        self.seconds += ev.seconds
        return ev

    def run(self, lower: np.ndarray, upper: np.ndarray, arrived_by=None) -> bool:
        """Walk to the goal; True if every step is valid and the arrival passes.

        Args:
            lower: (D,) lower bounds.
            upper: (D,) upper bounds.
            arrived_by: the :class:`GuardedEvaluation` of the edge that added the vertex, or
                None (the start).
        """
        space, goal = self.planner.space, self.planner.problem.goal
        q, g = self.q_from, self.goal_q
        if float(np.abs(g - q).max()) <= self.tiny:  # the vertex is the goal
            ev = self._evaluate(q, q) if arrived_by is None else arrived_by
            if not bool(ev.valid[0]):
                self.reason, self.judged_invalid = ev.reasons[0], True
                return False
            self.reason = goal.check_arrival(ev.result)
            return self.reason == "ok"
        max_steps = None
        while True:
            near = space.nearest(g, q[None])
            if max_steps is None:
                max_steps = self.MAX_STEP_FACTOR * math.ceil(near.distance / self.dx) + 1
            last = near.distance <= self.dx
            q_new = g.copy() if last else space.steer(near, q[None], g, self.dx)
            if not last and (
                len(self.vertices) >= max_steps or float(np.abs(q_new - q).max()) <= self.tiny
            ):
                self.reason = "no progress"
                return False
            if bool(((q_new < lower) | (q_new > upper)).any()):
                self.reason = "outside bounds"
                return False
            ev = self._evaluate(q, q_new)
            if not bool(ev.valid[0]):
                self.reason, self.judged_invalid = ev.reasons[0], True
                return False
            self.vertices.append(q_new)
            if last:
                self.reason = goal.check_arrival(ev.result)
                return self.reason == "ok"
            q = q_new


SCREEN_RTOL = 1e-9
"""Slack of the goal screen: far above the 1e-12 a screen may differ from the bound."""

DEGENERATE_RTOL = 1e-9
"""A step shorter than this fraction of the step size (largest coordinate change) adds no
vertex: the target lay on a tree vertex. Counted in ``n_degenerate``. A step size larger than
the box's widest side counts as that side, so that a huge step never makes every real step
"degenerate"."""
