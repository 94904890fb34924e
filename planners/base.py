"""The tree-planner loop shared by cRRT and mRRT: sample, target, extend, goal test, stop.

The loop is built from parts (as in OMPL): a :class:`~planners.Tree` with its nearest-vertex
index, the :class:`~planners.extend.Extender` step, a :class:`~planners.termination.Termination`
condition, and the goal connection (:class:`_Connection`). :class:`TreePlanner` only orders
them; :class:`~planners.RRT` and :class:`~planners.ManifoldRRT` choose the space.
"""

from __future__ import annotations

import math
import time

import numpy as np
import torch

from .config import RRTConfig
from .evaluation import Evaluator, evaluate_guarded
from .exceptions import InvalidConfigError, InvalidProblemError
from .extend import Counters, Extender
from .metrics import smoothness_nrmse
from .problem import PlanningProblem
from .result import PlanMetrics, PlanResult, PlanStatus
from .space import INDEX_KINDS, Space
from .stream import RandomStream
from .termination import Progress, Termination, from_config
from .tree import Tree


def check_planner_inputs(problem, evaluator, weights, stream) -> None:
    """The checks every planner's constructor makes of what it is given.

    Raises:
        InvalidProblemError: ``problem`` is not a :class:`PlanningProblem`.
        InvalidConfigError: ``evaluator`` has no ``evaluate``, ``weights`` (None or (D,)) has
            another length than the problem's D, or ``stream`` is not a :class:`RandomStream`.
    """
    if not isinstance(problem, PlanningProblem):
        raise InvalidProblemError(
            f"problem must be a PlanningProblem; got {type(problem).__name__}"
        )
    if not callable(getattr(evaluator, "evaluate", None)):
        raise InvalidConfigError(
            f"evaluator must have an evaluate(q_from, q_to) method; got {type(evaluator).__name__}"
        )
    if weights is not None and len(weights) != problem.dim:
        raise InvalidConfigError(f"weights must have D={problem.dim} entries; got {len(weights)}")
    if stream is not None and not isinstance(stream, RandomStream):
        raise InvalidConfigError(f"stream must be a RandomStream; got {type(stream).__name__}")


class TreePlanner:
    """A single-tree RRT over a problem, judged by an evaluator, in a :class:`Space`.

    Life cycle as in OMPL: construct (validated), :meth:`solve` (runs until the goal is
    satisfied or a budget is spent; never raises for expected failures), :meth:`clear` (restart
    the random stream, so the next solve repeats the first; no tree is kept between solves).

    Each iteration: a random point (the goal's :meth:`~planners.Goal.sample` with probability
    ``goal_bias``, else :meth:`_random_point`); the space's target for it (mRRT projects it);
    one :meth:`~planners.extend.Extender.extend` of the tree toward the target (its nearest
    vertex, a step, the evaluation); the goal test of a new vertex. The loop works on float64
    NumPy arrays; the evaluator and the goal get copies, so they can never change the tree.

    How a path ends: a vertex that passes the goal test is connected to the goal's own
    configuration (:meth:`planners.Goal.configuration`, where the goal has one) by steps of
    the space (cRRT: a straight segment; mRRT: along the geodesic, the last step landing on
    the goal itself), each judged by the evaluator like any expansion; the edge that arrives
    must also pass :meth:`planners.Goal.check_arrival`. If any of them fails the connection is
    dropped (its vertices are not kept) and the search goes on. A found path's last vertex is
    then the goal configuration: bit for bit where a step lands on it, within
    ``DEGENERATE_RTOL`` steps where the tree had already reached it. ``PlanResult.end`` says
    how the path ended.

    Where the evaluator has ``check_state(q: (D,) tensor) -> str`` ("ok" or why not), the
    start and the goal's configuration are checked first: a run with a bad one returns
    ``invalid_start`` / ``invalid_goal`` without growing a tree.

    Subclasses pass their space to ``__init__`` (or implement :meth:`_make_space`) and may
    override :meth:`_random_point`.

    Args:
        problem: the problem.
        evaluator: judges each expansion.
        config: the settings.
        stream: the random stream; default ``RandomStream(config.seed)``. Pass a
            :class:`~planners.RecordedStream` to replay another run's numbers.
        space: the space to grow in (default: :meth:`_make_space`).
    """

    name = "tree"
    space: Space

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        config: RRTConfig,
        stream: RandomStream | None = None,
        space: Space | None = None,
    ) -> None:
        check_planner_inputs(problem, evaluator, config.weights, stream)
        if space is not None and not isinstance(space, Space):
            raise InvalidConfigError(f"space must be a Space; got {type(space).__name__}")
        if config.nearest_index not in INDEX_KINDS:
            raise InvalidConfigError(
                f"nearest_index must be one of {INDEX_KINDS}; got {config.nearest_index!r}"
            )
        self.problem = problem
        self.evaluator = evaluator
        self.config = config
        self.stream = RandomStream(config.seed) if stream is None else stream
        self._lower = problem.lower.numpy()
        self._span = (problem.upper - problem.lower).numpy()
        self._upper = problem.upper.numpy()
        self._dim = problem.dim
        from .step_kernels import box_point  # Numba, imported where a planner runs

        self._box_point = box_point
        box_point(self._lower, np.zeros(self._dim), self._span)  # compile or load it now
        self.space = self._make_space() if space is None else space
        self.clear()

    def _make_space(self) -> Space:
        """The default space of this planner (subclasses that take no ``space`` implement it)."""
        raise InvalidConfigError(f"{type(self).__name__} needs a space")

    def clear(self) -> None:
        """Restart the random stream: the next :meth:`solve` repeats the first exactly."""
        self.stream.reset()

    def _random_point(self) -> np.ndarray:
        """A uniform point (D,) in the problem's box."""
        return self._box_point(self._lower, self.stream.uniform(self._dim), self._span)

    def _tiny(self) -> float:
        """A step shorter than this (largest coordinate change) is no step."""
        return DEGENERATE_RTOL * min(self.config.step_size, float(self._span.max()))

    def _tree(self, root: np.ndarray, toward_root: bool = False) -> Tree:
        """A tree rooted at ``root`` (D,) with this planner's nearest-vertex index."""
        return Tree(root, toward_root, self.space.index(self.config.nearest_index))

    def _extender(self, counters: Counters, land_on_target: bool) -> Extender:
        return Extender(
            self.space,
            self.evaluator,
            self.problem.goal,
            self._lower,
            self._upper,
            self.config.step_size,
            self._tiny(),
            counters,
            land_on_target,
        )

    def _termination(self, termination: Termination | None) -> Termination:
        if termination is None:
            return from_config(self.config)
        if not isinstance(termination, Termination):
            raise InvalidConfigError(
                f"termination must be a Termination; got {type(termination).__name__}"
            )
        return termination

    def _check_ends(self) -> tuple[PlanStatus, str] | None:
        """The evaluator's ``check_state`` verdict on start and goal configuration, if any."""
        check = getattr(self.evaluator, "check_state", None)
        if not callable(check):
            return None
        ends = [(PlanStatus.INVALID_START, "start", self.problem.start.numpy())]
        gq = self.problem.goal.configuration()
        if gq is not None:
            ends.append((PlanStatus.INVALID_GOAL, "goal", gq))
        for status, label, q in ends:
            try:
                why = str(check(torch.from_numpy(np.array(q, dtype=np.float64))))
            except Exception as e:  # noqa: BLE001  (user code: its fault is the verdict)
                why = f"check_state raised {type(e).__name__}: {e}"
            if why != "ok":
                return status, f"{label}: {why}"
        return None

    def _refused(self, status: PlanStatus, reason: str, t0: float) -> PlanResult:
        """The result of a run refused before it began (an invalid start or goal)."""
        start = self.problem.start.clone()
        metrics = PlanMetrics(
            path_length=1,
            n_samples=0,
            tree_size=1,
            n_invalid=0,
            smoothness=0.0,
            iterations=0,
            n_projection_failures=0,
            n_degenerate=0,
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=0.0,
        )
        from collections import Counter

        return PlanResult(
            status=status,
            path=start[None],
            vertices=start[None].clone(),
            parents=torch.tensor([-1]),
            goal_distance=float("nan"),
            metrics=metrics,
            invalid_reasons=Counter({reason: 1}),
            planner=self.name,
        )

    def solve(
        self, termination: Termination | None = None, approximate: bool = False
    ) -> PlanResult:
        """Grow the tree until the goal is reached or the termination condition holds.

        Args:
            termination: when to stop (default: the config's budgets, :func:`from_config`).
            approximate: report an unsuccessful run that got closer to the goal than the
                start as ``approximate_solution`` (the budget that ended it in
                ``result.stopped_by``) instead of by that budget's status.

        Returns:
            A :class:`PlanResult`; ``status`` says whether the goal was reached.
        """
        p, space, goal = self.problem, self.space, self.problem.goal
        t0 = time.perf_counter()
        term = self._termination(termination)
        refused = self._check_ends()
        if refused is not None:
            return self._refused(*refused, t0)
        tol, dx, bias = goal.tolerance, self.config.step_size, self.config.goal_bias
        tiny = self._tiny()
        tree = self._tree(p.start.numpy())
        counts = Counters()
        extender = self._extender(counts, land_on_target=False)
        start = tree.vertices[0].copy()  # the goal's own copy
        best, best_lb = 0, goal.lower_bound(start, space)
        n_conn = n_conn_fail = 0
        lower, upper = self._lower, self._upper
        goal_q = goal.configuration()
        progress = Progress(started=t0)
        status = None
        end = "not reached"

        def arrive(i: int, arrived_by=None) -> bool:
            """Connect vertex i (added by the evaluation ``arrived_by``, None for the start) to
            the goal configuration; True (the path ends there) or False (the connection is
            dropped and counted)."""
            nonlocal best, end, n_conn, n_conn_fail
            if goal_q is None:  # a goal region without a configuration: the vertex is the end
                best, end = i, "within tolerance"
                return True
            n_conn += 1
            conn = _Connection(self, tree.vertices[i], goal_q, dx, tiny)
            ok = conn.run(lower, upper, arrived_by)
            counts.n_samples += conn.n_evaluated
            counts.eval_time += conn.seconds
            if not ok:
                n_conn_fail += 1
                end = "connection failed"
                if conn.judged_invalid:
                    counts.n_invalid += 1
                counts.reasons[f"goal connection: {conn.reason}"] += 1
                return False
            parent = i
            for q in conn.vertices:
                parent = tree.add(q, parent)
            best, end = parent, "connected"
            return True

        if best_lb <= tol and goal.distance(start, space) <= tol and goal.accept(start):
            if arrive(0):
                status = PlanStatus.SUCCESS
        stream, random_point, target_of = self.stream, self._random_point, space.target
        screen_rtol = 1 + SCREEN_RTOL
        screen_bound = max(best_lb, tol) * screen_rtol
        while status is None:
            progress.n_samples = counts.n_samples
            progress.tree_size = len(tree)
            status = term.check(progress)
            if status is not None:
                break
            progress.iterations += 1
            if stream.random() < bias:
                q_rand = np.asarray(goal.sample(stream), dtype=np.float64)
            else:
                q_rand = random_point()
            target = target_of(q_rand)
            if target is None:
                counts.n_projection_failures += 1
                continue
            step = extender.extend(tree, target)
            if step.index < 0:
                continue
            qg = step.point  # the goal's own copy (the tree holds another)
            # the bound itself only where its estimate may beat the best or meet the tolerance
            if goal.screen(qg, space) <= screen_bound:
                lb = goal.lower_bound(qg, space)
                if lb < best_lb:
                    best, best_lb = step.index, lb
                    screen_bound = max(best_lb, tol) * screen_rtol
                if lb <= tol and goal.distance(qg, space) <= tol and goal.accept(qg):
                    if arrive(step.index, step.evaluation):
                        status = PlanStatus.SUCCESS
        stopped_by = None
        if status is not PlanStatus.SUCCESS and approximate and best != 0:
            status, stopped_by = PlanStatus.APPROXIMATE_SOLUTION, status
        path_idx = tree.path_to_root(best)[::-1]
        vertices = torch.from_numpy(tree.vertices.copy())
        path = vertices[torch.tensor(path_idx)]
        metrics = PlanMetrics(
            path_length=len(path),
            n_samples=counts.n_samples,
            tree_size=len(tree),
            n_invalid=counts.n_invalid,
            smoothness=smoothness_nrmse(path),
            iterations=progress.iterations,
            n_projection_failures=counts.n_projection_failures,
            n_degenerate=counts.n_degenerate,
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=counts.eval_time,
            n_connections=n_conn,
            n_connection_failures=n_conn_fail,
        )
        return self._finish(
            PlanResult(
                status=status,
                path=path,
                vertices=vertices,
                parents=torch.tensor(tree.parents, dtype=torch.long),
                goal_distance=goal.distance(tree.vertices[best].copy(), space),
                metrics=metrics,
                invalid_reasons=counts.reasons,
                planner=self.name,
                end=end,
                stopped_by=stopped_by,
            )
        )

    def _finish(self, result: PlanResult) -> PlanResult:
        """Shortcut a found path where ``config.shortcut`` asks for it: ``path`` and the path
        metrics become the shortcut path's, ``result.shortcut`` holds both (the tree stays as
        grown; the shortcut's evaluations are not samples of the plan)."""
        if self.config.shortcut <= 0 or not result.success or len(result.path) < 3:
            return result
        from .shortcut import shortcut_path

        path, report = shortcut_path(self, result.path.numpy(), self.config.shortcut)
        result.path = torch.from_numpy(path)
        result.metrics.path_length = report.path_length_after
        result.metrics.smoothness = report.smoothness_after
        result.shortcut = report
        return result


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
            if not ev.flags[0]:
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
            if not ev.flags[0]:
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
