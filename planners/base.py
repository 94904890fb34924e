"""The tree-planner loop shared by cRRT and mRRT: sample, nearest, steer, evaluate, add, stop."""

from __future__ import annotations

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
        done = best_lb <= tol and goal.distance(start, space) <= tol and goal.accept(start)
        status = PlanStatus.SUCCESS if done else PlanStatus.ITERATION_LIMIT
        n_samples = n_invalid = n_proj_fail = n_degen = iters = 0
        eval_time = 0.0
        reasons: Counter = Counter()
        lower, upper = self._lower, self._upper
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
                    best = n - 1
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
        )


SCREEN_RTOL = 1e-9
"""Slack of the goal screen: far above the 1e-12 a screen may differ from the bound."""

DEGENERATE_RTOL = 1e-9
"""A step shorter than this fraction of the step size (largest coordinate change) adds no
vertex: the target lay on a tree vertex. Counted in ``n_degenerate``. A step size larger than
the box's widest side counts as that side, so that a huge step never makes every real step
"degenerate"."""
