"""OMPL's geometric planners on our problems: our box, metric, evaluator, goal and seed, and a
:class:`~planners.PlanResult` with the metrics of cRRT and mRRT.

OMPL plans; everything that judges a motion is ours. The motion validator calls the
evaluator for each edge in the direction the robot will move along the returned path;
a vertex that satisfies the goal is connected to the goal's configuration as cRRT does; a
projected planner (OMPL's ``ProjectedStateSpace`` on an :class:`AnalyticConstraint`) judges
every straight step of its discrete geodesics. This module imports OMPL only when a planner
is constructed.
"""

from __future__ import annotations

import math
import time
from collections import Counter, deque
from contextlib import contextmanager
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import torch

from ..base import check_planner_inputs
from ..evaluation import Evaluator, evaluate_guarded
from ..exceptions import InvalidConfigError, InvalidProblemError, PlannerError
from ..goals import Goal
from ..metrics import smoothness_nrmse
from ..problem import PlanningProblem
from ..result import PlanMetrics, PlanResult, PlanStatus
from ..space import VectorSpace
from ..stream import RandomStream
from ._import import OMPLUnavailableError, ompl_modules, ompl_version
from .config import OMPLConfig
from .constraint import AnalyticConstraint

SCREEN_RTOL = 1e-9
"""Slack of the goal screen (as cRRT's): far above the relative 1e-12 by which a goal's
:meth:`~planners.Goal.screen` may differ from its lower bound."""


@dataclass(frozen=True)
class PlannerSpec:
    """A registered OMPL planner.

    Attributes:
        ompl_class: the class in ``ompl.geometric``.
        display: the name in results and tables.
        projected: plans on an :class:`AnalyticConstraint` (OMPL's ``ProjectedStateSpace``).
        connects_goal: a single-tree planner that stops at the first vertex satisfying the
            goal; that vertex is connected to the goal configuration as cRRT does. The
            bidirectional planners root their goal tree at the goal configuration instead.
        directional: OMPL's source judges every edge it returns in the direction of motion
            (single trees; RRTConnect's and BiTRRT's goal trees in reverse). Where not
            (BKPIECE1 judges goal-tree edges away from the goal), a path's edges are judged
            again forward after the solve, and a run whose path fails that is no success.
    """

    ompl_class: str
    display: str
    projected: bool = False
    connects_goal: bool = False
    directional: bool = True


PLANNERS = MappingProxyType(
    {
        "ompl-rrt": PlannerSpec("RRT", "OMPL-RRT", connects_goal=True),
        "ompl-rrtconnect": PlannerSpec("RRTConnect", "OMPL-RRTConnect"),
        "ompl-kpiece1": PlannerSpec("KPIECE1", "OMPL-KPIECE1", connects_goal=True),
        "ompl-bkpiece1": PlannerSpec("BKPIECE1", "OMPL-BKPIECE1", directional=False),
        "ompl-bitrrt": PlannerSpec("BiTRRT", "OMPL-BiTRRT"),
        "ompl-projected-rrt": PlannerSpec(
            "RRT", "OMPL-Projected-RRT", projected=True, connects_goal=True
        ),
        "ompl-projected-rrtconnect": PlannerSpec(
            "RRTConnect", "OMPL-Projected-RRTConnect", projected=True
        ),
    }
)
"""The OMPL planners by name (read-only). Another single-threaded class of ``ompl.geometric``
may be named by its class name (e.g. "RRTstar", "LBKPIECE1", "BITstar"); its paths' edges are
then judged again in the direction of motion after the solve where the planner did not judge
them so. The multi-threaded ones (:data:`THREADED`) are refused."""


THREADED = frozenset({"PRM", "PRMstar", "LazyPRM", "LazyPRMstar", "SPARS", "SPARStwo"})
"""OMPL planners that grow their graph in a second thread: it calls back into Python (our
evaluator) while ``solve`` holds the interpreter lock, so it would hang; they are refused."""


def planner_spec(name: str, projected: bool = False) -> PlannerSpec:
    """The spec of a registered name ("ompl-rrt") or of an ``ompl.geometric`` class name.

    Raises:
        InvalidConfigError: ``name`` is not a string.
    """
    if not isinstance(name, str) or not name:
        raise InvalidConfigError(f"planner must be a non-empty string; got {name!r}")
    spec = PLANNERS.get(name.lower())
    if spec is not None:
        return spec
    prefix = "OMPL-Projected-" if projected else "OMPL-"
    return PlannerSpec(name, prefix + name, projected=projected, directional=False)


@contextmanager
def _log_level(ou, level):
    """OMPL's process-wide log level set to ``level`` for a block, restored afterwards."""
    before = ou.getLogLevel()
    ou.setLogLevel(level)
    try:
        yield
    finally:
        ou.setLogLevel(before)


class OMPLPlanner:
    """An OMPL geometric planner on a :class:`~planners.PlanningProblem` with our evaluator.

    - Space: the problem's box, with the weighted Euclidean metric of
      :class:`OMPLConfig` (OMPL plans in coordinates scaled by the weights).
    - Motions: OMPL's motion validator is the evaluator: ``checkMotion(s1, s2)`` calls
      ``evaluator.evaluate(q_from=s1, q_to=s2)``. OMPL's RRTConnect and BiTRRT judge goal-tree
      edges in reverse (new state -> its parent, toward the goal), so every edge of a returned
      path was judged in the direction of motion; after each solve the path's edges are
      checked against the judged ones, and an edge a planner judged only the other way
      (BKPIECE1, PRM, ...) is judged again forward (counted in ``n_samples``; an invalid one
      fails the run). A projected planner judges every straight step of a discrete geodesic
      (see :class:`ProjectedOMPLPlanner`). The edge that arrives at the goal configuration
      must also pass :meth:`planners.Goal.check_arrival`.
    - Goal: the problem's :class:`~planners.Goal`, measured in the same metric; OMPL samples
      it through :meth:`~planners.Goal.sample` from a :class:`~planners.RandomStream` of the
      seed. A single-tree planner's vertex that satisfies the goal is connected to the goal
      configuration by straight steps of at most ``step_size``, each judged (cRRT's rule);
      if one fails the vertex does not count and the search goes on.
    - Seed and determinism: OMPL draws from one process-wide generator. Before each solve it
      is reseeded from ``config.seed`` (OMPL warns that reseeding after the first draw breaks
      determinism; that is true of objects created before the reseed, and every object of a
      run is created after it, so the warning is silenced). The run is single-threaded and
      ends by an iteration or sample budget, so the same seed gives the same tree, path and
      record in any process. A run that ends by ``max_time_s`` does not repeat.
    - Result: a :class:`~planners.PlanResult` with cRRT's metrics: ``n_samples`` counts
      motions judged (each ``checkMotion``, each goal-connection step, each re-judged edge),
      ``iterations`` the planner loop's iterations, ``tree_size`` OMPL's planner-data
      vertices; ``vertices``/``parents`` are that graph as a tree rooted at the start.

    Side effects: OMPL's log level is set to warnings during a solve and restored after it;
    its generator's seed stays as this run left it.

    Args:
        problem: the problem.
        evaluator: judges each motion (``evaluate(q_from (B, D), q_to (B, D))``).
        config: the settings (default ``OMPLConfig()``).
        planner: a name of :data:`PLANNERS` or a class name of ``ompl.geometric``.
        stream: the goal's random stream (default ``RandomStream(config.seed)``).

    Raises:
        OMPLUnavailableError: OMPL is not installed, or this OMPL lacks the planner.
        InvalidProblemError, InvalidConfigError: bad problem, evaluator or settings.
    """

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        config: OMPLConfig | None = None,
        planner: str = "ompl-rrt",
        stream: RandomStream | None = None,
        constraint: AnalyticConstraint | None = None,
    ) -> None:
        config = OMPLConfig() if config is None else config
        if not isinstance(config, OMPLConfig):
            raise InvalidConfigError(f"config must be an OMPLConfig; got {type(config).__name__}")
        check_planner_inputs(problem, evaluator, config.weights, stream)
        self.spec = planner_spec(planner, projected=constraint is not None)
        if self.spec.projected and constraint is None:
            raise InvalidConfigError(
                f"planner {planner!r} plans on a constraint: use ProjectedOMPLPlanner with an "
                "AnalyticConstraint"
            )
        if constraint is not None and not self.spec.projected:
            raise InvalidConfigError(
                f"planner {planner!r} does not plan on a constraint; name a projected one "
                f"({', '.join(k for k, s in PLANNERS.items() if s.projected)})"
            )
        if self.spec.ompl_class in THREADED:
            raise InvalidConfigError(
                f"OMPL's {self.spec.ompl_class} grows its roadmap in a second thread that calls "
                "the evaluator while solve holds Python's interpreter lock (it would hang); use "
                "a single-threaded planner such as RRT, RRTConnect, KPIECE1 or RRTstar"
            )
        self._ns = ompl_modules(f"planner {planner!r}")
        if not hasattr(self._ns.og, self.spec.ompl_class):
            raise OMPLUnavailableError(
                f"planner {planner!r} needs ompl.geometric.{self.spec.ompl_class}, which the "
                f"installed ompl {ompl_version()} does not bind"
            )
        self.problem, self.evaluator, self.config = problem, evaluator, config
        self.constraint = constraint
        self.name = self.spec.display
        self.stream = RandomStream(config.seed) if stream is None else stream
        w = np.ones(problem.dim) if config.weights is None else np.asarray(config.weights, float)
        self.space = VectorSpace(w, norm=2)  # the goal's metric: the one OMPL plans in
        if constraint is not None:
            self._check_constraint(constraint)
        self.clear()

    def _check_constraint(self, c: AnalyticConstraint) -> None:
        if not isinstance(c, AnalyticConstraint):
            raise InvalidConfigError(
                f"constraint must be an AnalyticConstraint; got {type(c).__name__}"
            )
        if c.dim != self.problem.dim:
            raise InvalidConfigError(
                f"the constraint is on D={c.dim} coordinates; the problem has {self.problem.dim}"
            )
        ends = [("start", self.problem.start.numpy())]
        gq = self.problem.goal.configuration()
        if gq is not None:
            ends.append(("goal", gq))
        for label, q in ends:
            v = c.violation(q)
            if not v <= c.tolerance:
                raise InvalidProblemError(
                    f"the {label} is off the constraint {c.name!r}: ||F|| = {v:.3g} > tolerance "
                    f"{c.tolerance:g} (project it first: AnalyticConstraint.project)"
                )

    def clear(self) -> None:
        """Restart the goal's random stream: the next :meth:`solve` repeats the first."""
        self.stream.reset()

    def solve(self) -> PlanResult:
        """Plan until the goal is reached or a budget runs out (never raises for a failed
        search).

        Returns:
            A :class:`~planners.PlanResult`; ``status`` says whether the goal was reached.
        """
        self.clear()
        return _Run(self).solve()


class ProjectedOMPLPlanner(OMPLPlanner):
    """OMPL's ``ProjectedStateSpace`` on an analytic constraint F(q) = 0 with an OMPL planner
    (default RRT), judged by our evaluator: the true constraint as an anchor for mRRT.

    OMPL samples the box and projects each sample onto F = 0 (Newton with the constraint's
    Jacobian, calling ``constraint.function``/``jacobian``) and steers along discrete
    geodesics. Each motion OMPL asks about is walked here as OMPL's projected space does:
    from s1 toward s2 in steps of ``config.geodesic_step``, each step projected; it fails
    where a projection does not converge, a step leaves the box, grows past ``lambda_`` times
    the step, or gets no closer. The straight steps of that walk are judged by the evaluator
    in one batch (the arrival at the goal on its own), and the returned path holds every
    step, so its straight edges are exactly the judged ones and lie within a step of the
    manifold. A goal vertex is connected to the goal configuration along such a geodesic.

    Start and goal must satisfy the constraint within its tolerance.

    Args:
        problem: the problem.
        evaluator: judges each step.
        constraint: F and its Jacobian on the problem's D coordinates.
        config: the settings (``geodesic_step`` and ``lambda_`` are the projected ones).
        planner: a projected name of :data:`PLANNERS` or a class of ``ompl.geometric``.
        stream: the goal's random stream.
    """

    def __init__(
        self,
        problem: PlanningProblem,
        evaluator: Evaluator,
        constraint: AnalyticConstraint,
        config: OMPLConfig | None = None,
        planner: str = "ompl-projected-rrt",
        stream: RandomStream | None = None,
    ) -> None:
        if constraint is None:
            raise InvalidConfigError(
                f"planner {planner!r} plans on a constraint: pass an AnalyticConstraint"
            )
        super().__init__(problem, evaluator, config, planner, stream, constraint)


class _Run:
    """One solve: OMPL's objects, the callbacks they call, and the counters behind the metrics.

    Coordinates: OMPL sees y = w * q (w the metric's weights); every callback converts."""

    def __init__(self, p: OMPLPlanner) -> None:
        self.p = p
        self.ob, self.og, self.ou = p._ns.ob, p._ns.og, p._ns.ou
        prob, cfg = p.problem, p.config
        self.dim = prob.dim
        self.w = np.asarray(p.space.weights, dtype=np.float64)
        self.unit = bool((self.w == 1.0).all())
        self.lower_y, self.upper_y = prob.lower.numpy() * self.w, prob.upper.numpy() * self.w
        self.goal: Goal = prob.goal
        self.tol = self.goal.tolerance
        self.start_q = prob.start.numpy().copy()
        self.start_y = self._y(self.start_q)
        gq = self.goal.configuration()
        self.goal_q = None if gq is None else gq.copy()
        self.goal_y = None if gq is None else self._y(gq)
        self.goal_key = None if gq is None else self.goal_y.tobytes()
        self.exact = {self.start_y.tobytes(): self.start_q}  # y -> q without rounding
        if gq is not None:
            self.exact[self.goal_key] = self.goal_q
        self.n_samples = self.n_invalid = self.n_proj_fail = 0
        self.n_conn = self.n_conn_fail = self.n_rejudged = 0
        self.iterations = 0
        self.eval_time = 0.0
        self.reasons: Counter = Counter()
        self.judged: set[bytes] = set()  # a.tobytes() + b.tobytes() of edges judged valid
        self.geodesics: dict[bytes, np.ndarray] = {}  # the same key -> (T, D) judged steps
        self.connections: dict[bytes, np.ndarray | None] = {}  # vertex -> (S, D) to the goal
        self.stop = PlanStatus.ITERATION_LIMIT
        c = p.constraint
        self.constraint = c
        self.delta = cfg.geodesic_step
        self.lam = cfg.lambda_

    # ------------------------------------------------------------------ coordinates

    def _y(self, q: np.ndarray) -> np.ndarray:
        return q.copy() if self.unit else q * self.w

    def _q(self, y: np.ndarray) -> np.ndarray:
        q = self.exact.get(y.tobytes())
        if q is not None:
            return q.copy()
        return y.copy() if self.unit else y / self.w

    # ------------------------------------------------------------------ judging motions

    def _evaluate(self, qa: np.ndarray, qb: np.ndarray):
        ev = evaluate_guarded(self.p.evaluator, torch.from_numpy(qa), torch.from_numpy(qb))
        self.eval_time += ev.seconds
        return ev

    def _arrival_ok(self, ev) -> bool:
        why = self.goal.check_arrival(ev.result)
        if why != "ok":
            self.n_invalid += 1
            self.reasons[f"goal arrival: {why}"] += 1
            return False
        return True

    def check(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Judge the motion a -> b (y coordinates, (D,) each).

        A straight motion longer than ``step_size`` (KPIECE1's goal samples and its box of
        near samples, PRM's edges) is judged as ceil(length / step_size) equal steps in turn,
        each one sample, so that no edge the evaluator sees is longer than cRRT's; the path
        then holds the intermediate points. A projected motion is one sample."""
        if self.constraint is not None:
            self.n_samples += 1
            return self._check_geodesic(a, b)
        d = float(np.linalg.norm(b - a))
        n = max(1, math.ceil(d / self.p.config.step_size * (1 - 1e-12)))
        pts = [a] + [a + (k / n) * (b - a) for k in range(1, n)] + [b]
        kb = b.tobytes()
        for x, y in zip(pts[:-1], pts[1:], strict=True):
            self.n_samples += 1
            ev = self._evaluate(self._q(x)[None], self._q(y)[None])
            if not bool(ev.valid[0]):
                self.n_invalid += 1
                self.reasons[ev.reasons[0]] += 1
                return False
        if kb == self.goal_key and a.tobytes() != kb and not self._arrival_ok(ev):
            return False
        key = a.tobytes() + kb
        self.judged.add(key)
        if n > 1:
            self.geodesics[key] = np.stack(pts)
        return True

    def _check_geodesic(self, a: np.ndarray, b: np.ndarray) -> bool:
        steps, why = self.geodesic(a, b)
        if steps is None:
            self.n_invalid += 1
            self.n_proj_fail += why.startswith("projection")
            self.reasons[f"no geodesic: {why}"] += 1
            return False
        q = np.stack([self._q(s) for s in steps])
        arrives = b.tobytes() == self.goal_key and len(steps) > 1
        k = len(q) - 1 if arrives else len(q)
        if k > 1:
            ev = self._evaluate(q[: k - 1], q[1:k])
            bad = np.flatnonzero(~ev.valid.numpy())
            if len(bad):
                self.n_invalid += 1
                self.reasons[ev.reasons[int(bad[0])]] += 1
                return False
        if arrives:
            ev = self._evaluate(q[-2:-1], q[-1:])
            if not bool(ev.valid[0]):
                self.n_invalid += 1
                self.reasons[ev.reasons[0]] += 1
                return False
            if not self._arrival_ok(ev):
                return False
        key = a.tobytes() + b.tobytes()
        self.judged.add(key)
        self.geodesics[key] = steps
        return True

    def _project(self, y: np.ndarray) -> tuple[np.ndarray, bool]:
        if self.unit:
            return self.constraint.project(y)
        q, ok = self.constraint.project(y / self.w)
        return q * self.w, ok

    def _satisfies(self, y: np.ndarray) -> bool:
        q = y if self.unit else y / self.w
        return self.constraint.violation(q) <= self.constraint.tolerance

    def geodesic(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray | None, str]:
        """The discrete geodesic a -> b: (T, D) points from a to b (both included), each
        step at most ``delta`` long and projected, or (None, why not)."""
        if not self._satisfies(b):
            return None, "the target is off the constraint"
        dist = float(np.linalg.norm(b - a))
        pts, x, total, delta = [a], a, 0.0, self.delta
        while True:
            r = float(np.linalg.norm(b - x))
            if r <= delta:
                if r > 0 or len(pts) == 1:
                    pts.append(b)
                return np.stack(pts), "ok"
            y, ok = self._project(x + (delta / r) * (b - x))
            if not ok:
                return None, "projection did not converge"
            if bool(((y < self.lower_y) | (y > self.upper_y)).any()):
                return None, "left the bounds"
            step = float(np.linalg.norm(y - x))
            if step > self.lam * delta:
                return None, "a step diverged"
            if float(np.linalg.norm(b - y)) >= r:
                return None, "no progress"
            total += step
            if total > self.lam * dist:
                return None, "longer than lambda times the distance"
            pts.append(y)
            x = y

    # ------------------------------------------------------------------ the goal

    def goal_distance(self, y: np.ndarray) -> float:
        """OMPL's distanceGoal: 0 for a vertex that satisfies the goal (and, for a
        single-tree planner, connects to its configuration), else >= the tolerance."""
        q = self._q(y)
        space = self.p.space
        screen = self.goal.screen(q, space)  # cRRT's order: the cheap estimate first
        if screen > self.tol * (1 + SCREEN_RTOL):
            return screen
        d = self.goal.distance(q, space)
        if d > self.tol:
            return d
        if not self.goal.accept(q):
            return self.tol
        if not self.p.spec.connects_goal or self.goal_y is None:
            return 0.0
        key = y.tobytes()
        if key not in self.connections:
            self.connections[key] = self.connect(y)
        return 0.0 if self.connections[key] is not None else self.tol

    def connect(self, y: np.ndarray) -> np.ndarray | None:
        """Judge the way from a vertex within tolerance to the goal configuration: (S, D)
        points after the vertex ending at the goal (S = 0 where the vertex is the goal), or
        None (the connection failed and is counted)."""
        g = self.goal_y
        if y.tobytes() == self.goal_key:  # added by an edge whose arrival was judged
            return np.empty((0, self.dim))
        self.n_conn += 1
        if self.constraint is not None:
            pts = [g]
        else:
            n = max(1, math.ceil(float(np.linalg.norm(g - y)) / self.p.config.step_size))
            pts = [y + (k / n) * (g - y) for k in range(1, n)] + [g]
        a = y
        for b in pts:
            if not self.check(a, b):
                self.n_conn_fail += 1
                return None
            a = b
        return np.stack(pts)

    def goal_sample(self) -> np.ndarray:
        return self._y(np.asarray(self.goal.sample(self.p.stream), dtype=np.float64))

    # ------------------------------------------------------------------ termination

    def terminate(self) -> bool:
        """The termination condition, evaluated by OMPL once per loop iteration."""
        cfg = self.p.config
        if cfg.max_samples is not None and self.n_samples >= cfg.max_samples:
            self.stop = PlanStatus.SAMPLE_LIMIT
            return True
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.stop = PlanStatus.TIME_LIMIT
            return True
        if self.iterations >= cfg.max_iterations:
            self.stop = PlanStatus.ITERATION_LIMIT
            return True
        self.iterations += 1
        return False

    # ------------------------------------------------------------------ the solve

    def solve(self) -> PlanResult:
        t0 = time.perf_counter()
        cfg = self.p.config
        self.deadline = None if cfg.max_time_s is None else t0 + cfg.max_time_s
        ou = self.ou
        start_done = self._start_in_goal()
        if start_done is not None:
            path = np.stack([self.start_y, *start_done])
            return self._result(t0, PlanStatus.SUCCESS, path, None, "connected")
        with _log_level(ou, ou.LogLevel.LOG_WARN):
            with _log_level(ou, ou.LogLevel.LOG_NONE):
                ou.RNG.setSeed(cfg.ompl_seed)  # every object of this run is created below
            si, space = self._space_information()
            pdef = self.ob.ProblemDefinition(si)
            start = space.allocState()
            self._write(start, self.start_y)
            pdef.addStartState(start)
            goal = self._goal_region(si)
            pdef.setGoal(goal)
            planner = getattr(self.og, self.p.spec.ompl_class)(si)
            if hasattr(planner, "setRange"):
                planner.setRange(cfg.step_size)
            if hasattr(planner, "setGoalBias"):
                planner.setGoalBias(cfg.goal_bias)
            planner.setProblemDefinition(pdef)
            planner.setup()
            try:
                status = planner.solve(self.ob.PlannerTerminationCondition(self.terminate))
            finally:  # OMPL holds the callbacks; no reference back, so nothing outlives the run
                self._validator = self._constraint_obj = None
            kind = status.getStatus()
            types = self.ob.PlannerStatus.PlannerStatusType
            if kind in (types.INVALID_START, types.INVALID_GOAL, types.UNRECOGNIZED_GOAL_TYPE):
                raise PlannerError(f"OMPL refused the problem: {status.asString()}")
            path = None
            if pdef.hasSolution():
                sp = pdef.getSolutionPath()
                path = np.stack([self._read(sp.getState(i)) for i in range(sp.getStateCount())])
            exact = kind == types.EXACT_SOLUTION and pdef.hasExactSolution()
            pd = self.ob.PlannerData(si)
            planner.getPlannerData(pd)
            tree = self._tree(pd)
        if exact:
            path, ok = self._complete(path)
            if ok:
                return self._result(t0, PlanStatus.SUCCESS, path, tree, "connected")
            end = "judged invalid in the direction of motion"
        else:
            end = "connection failed" if self.n_conn_fail else "not reached"
            if path is not None:
                path, _ = self._complete(path, rejudge=False)
            else:
                path = self.start_y[None]
        return self._result(t0, self.stop, path, tree, end)

    def _start_in_goal(self) -> list | None:
        """The start satisfies the goal: the points after it to the goal (a held start is
        judged start -> start), or None (it does not, or its connection failed)."""
        q = self.start_q
        if not (self.goal.distance(q, self.p.space) <= self.tol and self.goal.accept(q)):
            return None
        if self.goal_y is None:
            return []
        if self.start_y.tobytes() == self.goal_key:
            self.n_samples += 1
            ev = self._evaluate(q[None].copy(), q[None].copy())
            if not bool(ev.valid[0]):
                self.n_invalid += 1
                self.reasons[f"goal arrival: {ev.reasons[0]}"] += 1
                return None
            return [] if self._arrival_ok(ev) else None
        pts = self.connect(self.start_y)
        return None if pts is None else list(pts)

    def _space_information(self):
        ob, d = self.ob, self.dim
        rv = ob.RealVectorStateSpace(d)
        bounds = ob.RealVectorBounds(d)
        for i in range(d):
            bounds.setLow(i, float(self.lower_y[i]))
            bounds.setHigh(i, float(self.upper_y[i]))
        rv.setBounds(bounds)
        self._constraint_obj = None
        if self.constraint is None:
            si, space = ob.SpaceInformation(rv), rv
            self._read = self._read_vector
        else:
            self._constraint_obj = _ompl_constraint(ob, self)
            space = ob.ProjectedStateSpace(rv, self._constraint_obj)
            space.setDelta(self.delta)
            space.setLambda(self.lam)
            si = ob.ConstrainedSpaceInformation(space)
            self._read = self._read_indexed
        si.setStateValidityChecker(ob.AllValidStateValidityChecker(si))
        self._validator = _motion_validator(ob, si, self)
        si.setMotionValidator(self._validator)
        si.setup()
        return si, space

    def _read_vector(self, s) -> np.ndarray:
        return np.array(s[0 : self.dim], dtype=np.float64)

    def _read_indexed(self, s) -> np.ndarray:
        return np.array([s[i] for i in range(self.dim)], dtype=np.float64)

    def _write(self, s, y: np.ndarray) -> None:
        if self.constraint is None:
            s[0 : self.dim] = [float(v) for v in y]
        else:
            s.copy([float(v) for v in y])

    def _goal_region(self, si):
        run = self

        class GoalRegion(self.ob.GoalSampleableRegion):
            def distanceGoal(self, s):
                return run.goal_distance(run._read(s))

            def sampleGoal(self, s):
                run._write(s, run.goal_sample())

            def maxSampleCount(self):
                return 1 if run.goal_y is not None else 2**31 - 1

            def couldSample(self):
                return True

        g = GoalRegion(si)
        g.setThreshold(self.tol)
        return g

    def _tree(self, pd) -> tuple[np.ndarray, list[int]]:
        """OMPL's planner data as (V, D) y-coordinates rooted at the start, and parents."""
        n = pd.numVertices()
        ys = [self._read(pd.getVertex(i).getState()) for i in range(n)]
        adj: list[set] = [set() for _ in range(n)]
        for i in range(n):
            for j in pd.getEdges(i):
                adj[i].add(int(j))
                adj[int(j)].add(i)
        root = pd.getStartIndex(0) if pd.numStartVertices() else 0
        order, parent = [], {}
        for r in [root] + [i for i in range(n) if i != root]:
            if r in parent:
                continue
            parent[r] = -1
            queue = deque([r])
            while queue:
                i = queue.popleft()
                order.append(i)
                for j in sorted(adj[i]):
                    if j not in parent:
                        parent[j] = i
                        queue.append(j)
        index = {v: k for k, v in enumerate(order)}
        verts = np.stack([ys[i] for i in order]) if order else self.start_y[None]
        parents = [index[parent[i]] if parent[i] >= 0 else -1 for i in order] or [-1]
        return verts, parents

    def _complete(self, path: np.ndarray, rejudge: bool = True) -> tuple[np.ndarray, bool]:
        """The path with its goal connection and geodesic steps, every edge judged in the
        direction of motion (re-judging those that were not, where ``rejudge``)."""
        pts = list(path)
        if self.p.spec.connects_goal and self.goal_y is not None:
            tail = self.connections.get(pts[-1].tobytes())
            if tail is not None:
                pts.extend(tail)
        out, ok = [pts[0]], True
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            key = a.tobytes() + b.tobytes()
            if key not in self.judged and rejudge:
                self.n_rejudged += 1
                ok = ok and self.check(a, b)
            steps = self.geodesics.get(key)
            out.extend(steps[1:] if steps is not None else [b])
        return np.stack(out), ok

    def _result(self, t0, status, path_y, tree, end) -> PlanResult:
        path = torch.from_numpy(np.stack([self._q(y) for y in path_y]))
        if tree is None:
            verts, parents = path.clone(), list(range(-1, len(path) - 1))
        else:
            verts = torch.from_numpy(np.stack([self._q(y) for y in tree[0]]))
            parents = tree[1]
        gdist = self.goal.distance(path[-1].numpy().copy(), self.p.space)
        success_end = "connected" if self.goal_y is not None else "within tolerance"
        metrics = PlanMetrics(
            path_length=len(path),
            n_samples=self.n_samples,
            tree_size=len(verts),
            n_invalid=self.n_invalid,
            smoothness=smoothness_nrmse(path),
            iterations=self.iterations,
            n_projection_failures=self.n_proj_fail,
            n_degenerate=0,
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=self.eval_time,
            n_connections=self.n_conn,
            n_connection_failures=self.n_conn_fail,
        )
        return PlanResult(
            status=status,
            path=path,
            vertices=verts,
            parents=torch.tensor(parents, dtype=torch.long),
            goal_distance=float(gdist),
            metrics=metrics,
            invalid_reasons=self.reasons,
            planner=self.p.name,
            end=end if status is not PlanStatus.SUCCESS else success_end,
        )


def _motion_validator(ob, si, run: _Run):
    """OMPL's motion validator: ``checkMotion(s1, s2)`` judges s1 -> s2 by the evaluator."""

    class MotionValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2):
            return run.check(run._read(s1), run._read(s2))

    return MotionValidator(si)


def _ompl_constraint(ob, run: _Run):
    """The analytic constraint as OMPL's ``Constraint`` in the scaled coordinates y = w q:
    F_y(y) = F(y / w), J_y(y) = J(y / w) / w."""
    c, w, unit = run.constraint, run.w, run.unit

    class Constraint(ob.Constraint):
        def function(self, x, out):
            out[:] = c.residual(x if unit else x / w)

        def jacobian(self, x, out):
            j = c.jacobian_at(x if unit else x / w)
            out[:, :] = j if unit else j / w[None, :]

    oc = Constraint(c.dim, c.codim, c.tolerance)
    oc.setMaxIterations(c.max_iterations)
    return oc


__all__ = [
    "PLANNERS",
    "THREADED",
    "PlannerSpec",
    "planner_spec",
    "OMPLPlanner",
    "ProjectedOMPLPlanner",
]
