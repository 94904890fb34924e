"""The tree-planner loop shared by cRRT and mRRT: sample, nearest, steer, evaluate, add, stop."""

from __future__ import annotations

import time
from collections import Counter

import torch

from .config import RRTConfig
from .evaluation import Evaluator, evaluate_guarded
from .exceptions import InvalidConfigError, InvalidProblemError
from .metrics import smoothness_nrmse
from .problem import PlanningProblem
from .result import PlanMetrics, PlanResult, PlanStatus


class TreePlanner:
    """A single-tree RRT over a problem, judged by an evaluator; subclasses define the geometry.

    Life cycle as in OMPL: construct (validated), :meth:`solve` (runs until the goal is within
    tolerance or a budget is spent; never raises for expected failures), :meth:`clear` (forget
    the tree and restart the random stream, so the next solve repeats the first).

    Subclasses implement ``_target`` (random point -> point to grow toward, or None),
    ``_extend`` (nearest vertex and the new point toward the target), ``_goal_distance`` and,
    optionally, a cheaper ``_goal_lower_bound``.
    """

    name = "tree"

    def __init__(self, problem: PlanningProblem, evaluator: Evaluator, config: RRTConfig) -> None:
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
        self.problem = problem
        self.evaluator = evaluator
        self.config = config
        self.clear()

    def clear(self) -> None:
        """Reset the random stream; the next :meth:`solve` is a fresh, reproducible run."""
        self._gen = torch.Generator().manual_seed(self.config.seed)

    # geometry hooks -----------------------------------------------------------------------
    def _target(self, q_rand: torch.Tensor) -> torch.Tensor | None:
        raise NotImplementedError

    def _extend(self, target: torch.Tensor, vertices: torch.Tensor) -> tuple[int, torch.Tensor]:
        """Index of the nearest vertex and the new point one step from it toward target."""
        raise NotImplementedError

    def _goal_distance(self, q: torch.Tensor) -> float:
        raise NotImplementedError

    def _goal_lower_bound(self, q: torch.Tensor) -> float:
        """A lower bound of :meth:`_goal_distance`; the exact distance is computed only when
        the bound is within tolerance."""
        return self._goal_distance(q)

    # the loop -------------------------------------------------------------------------------
    def _random_point(self) -> torch.Tensor:
        p = self.problem
        if float(torch.rand((), generator=self._gen, dtype=torch.float64)) < self.config.goal_bias:
            return p.goal.clone()
        u = torch.rand(p.dim, generator=self._gen, dtype=torch.float64)
        return p.lower + u * (p.upper - p.lower)

    def solve(self) -> PlanResult:
        """Grow the tree until the goal is reached or a budget runs out.

        Returns:
            A :class:`PlanResult`; ``status`` says whether the goal was reached.
        """
        cfg, p = self.config, self.problem
        t0 = time.perf_counter()
        cap = 256
        verts = torch.empty(cap, p.dim, dtype=torch.float64)
        parents: list[int] = [-1]
        verts[0] = p.start
        n = 1
        best, best_lb = 0, self._goal_lower_bound(p.start)
        done = best_lb <= p.tolerance and self._goal_distance(p.start) <= p.tolerance
        status = PlanStatus.SUCCESS if done else PlanStatus.ITERATION_LIMIT
        n_samples = n_invalid = n_proj_fail = n_degen = iters = 0
        eval_time = 0.0
        reasons: Counter = Counter()
        while status is not PlanStatus.SUCCESS and iters < cfg.max_iterations:
            if cfg.max_samples is not None and n_samples >= cfg.max_samples:
                status = PlanStatus.SAMPLE_LIMIT
                break
            iters += 1
            target = self._target(self._random_point())
            if target is None:
                n_proj_fail += 1
                continue
            i_near, q_new = self._extend(target, verts[:n])
            q_near = verts[i_near]
            if float((q_new - q_near).abs().max()) <= 1e-12:
                n_degen += 1
                continue
            n_samples += 1
            if bool(((q_new < p.lower) | (q_new > p.upper)).any()):
                n_invalid += 1
                reasons["outside bounds"] += 1
                continue
            ev = evaluate_guarded(self.evaluator, q_near[None], q_new[None])
            eval_time += ev.seconds
            if not bool(ev.valid[0]):
                n_invalid += 1
                reasons[ev.reasons[0]] += 1
                continue
            if n == cap:
                cap *= 2
                verts = torch.cat([verts, torch.empty_like(verts)])
            verts[n] = q_new
            parents.append(i_near)
            n += 1
            lb = self._goal_lower_bound(q_new)
            if lb < best_lb:
                best, best_lb = n - 1, lb
            if lb <= p.tolerance and self._goal_distance(q_new) <= p.tolerance:
                best = n - 1
                status = PlanStatus.SUCCESS
        path_idx = [best]
        while parents[path_idx[-1]] >= 0:
            path_idx.append(parents[path_idx[-1]])
        path = verts[torch.tensor(path_idx[::-1])]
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
            vertices=verts[:n].clone(),
            parents=torch.tensor(parents, dtype=torch.long),
            goal_distance=self._goal_distance(verts[best]),
            metrics=metrics,
            invalid_reasons=reasons,
            planner=self.name,
        )
