"""RRT-Connect (Kuffner & LaValle 2000) for cRRT and mRRT: a start tree and a goal tree, joined.

The evaluators are directional (a rollout from one configuration to another), so every edge
is judged in the direction the robot will move along the returned path: start-tree edges
parent -> child, goal-tree edges child -> parent (toward the goal root). The path is the start
tree's path to the meeting vertex followed by the goal tree's path from it to the root, the
goal configuration itself.
"""

from __future__ import annotations

import math
import time

import numpy as np
import torch

from .base import _Connection
from .evaluation import evaluate_guarded
from .exceptions import InvalidProblemError
from .extend import Counters, Extender, Extension, Step
from .manifold_rrt import ManifoldRRT
from .metrics import smoothness_nrmse
from .result import PlanMetrics, PlanResult, PlanStatus
from .rrt import RRT
from .termination import Progress, Termination
from .tree import Tree

__all__ = ["BidirectionalPlanner", "Extension", "ManifoldRRTConnect", "RRTConnect", "Tree"]

MAX_STEP_FACTOR = _Connection.MAX_STEP_FACTOR
"""A CONNECT step may take at most ``MAX_STEP_FACTOR * ceil(d / dx) + 1`` extensions for a
first distance d (the goal connection's own bound, :class:`planners.base._Connection`)."""


class BidirectionalPlanner:
    """The RRT-Connect loop, mixed in before a tree planner (:class:`RRT` or
    :class:`ManifoldRRT`), whose space, evaluator, random points and settings it uses.

    Each iteration: a random point (:meth:`_random_point`) and the space's target for it (mRRT
    projects it); EXTEND the current tree one step toward it; if that added a vertex, CONNECT
    the other tree to it (extend repeatedly until trapped or reached); reached joins the trees
    and ends the run. Then the trees swap roles. ``goal_bias`` is not used: the goal tree takes
    its place. The run needs a goal with one configuration (the goal tree's root); the goal's
    tolerance is not used (the path ends on the configuration itself). The edge that arrives
    at the goal root must pass :meth:`planners.Goal.check_arrival`, else it counts invalid.

    ``n_samples`` counts every evaluated expansion (both trees); ``tree_size`` counts the
    vertices of both trees. In the result, ``vertices`` holds the start tree's vertices and
    then the goal tree's (whose root, parent -1, is the goal configuration).
    """

    def _check_goal(self) -> np.ndarray:
        goal_q = self.problem.goal.configuration()
        if goal_q is None:
            raise InvalidProblemError(
                f"{self.name} needs a goal with one configuration (the goal tree's root); got "
                f"{type(self.problem.goal).__name__}, a region without one"
            )
        return np.asarray(goal_q, dtype=np.float64)

    def _connect(
        self, extender: Extender, tree: Tree, target: np.ndarray, term: Termination, progress
    ) -> Step:
        """Extend ``tree`` toward ``target`` until trapped or reached (the CONNECT step).

        A connection that needs more than ``MAX_STEP_FACTOR * ceil(d / dx) + 1`` steps for a
        first distance d is not converging and counts as trapped, as does one that meets the
        termination condition (a sample or time budget)."""
        dx, steps, max_steps = self.config.step_size, 0, None
        counts = extender.counters
        while True:
            progress.n_samples = counts.n_samples
            if term.check(progress) is not None:
                return Step(Extension.TRAPPED)
            step = extender.extend(tree, target)
            if max_steps is None:
                max_steps = MAX_STEP_FACTOR * math.ceil(step.distance / dx) + 1
            steps += 1
            if step.state is not Extension.ADVANCED or steps >= max_steps:
                return Step(Extension.TRAPPED) if step.state is Extension.ADVANCED else step

    def solve(
        self, termination: Termination | None = None, approximate: bool = False
    ) -> PlanResult:
        """Grow both trees until they join or the termination condition holds.

        Args:
            termination: when to stop (default: the config's budgets).
            approximate: report an unsuccessful run whose start tree got closer to the goal
                than the start as ``approximate_solution`` (see :meth:`TreePlanner.solve`).

        Returns:
            A :class:`PlanResult`; ``status`` says whether the goal was reached.
        """
        p, space, goal = self.problem, self.space, self.problem.goal
        t0 = time.perf_counter()
        goal_q = self._check_goal()
        term = self._termination(termination)
        refused = self._check_ends()
        if refused is not None:
            return self._refused(*refused, t0)
        start_tree = self._tree(p.start.numpy().copy(), toward_root=False)
        goal_tree = self._tree(goal_q.copy(), toward_root=True)
        counts = Counters()
        extender = self._extender(counts, land_on_target=True)
        progress = Progress(started=t0)
        status = None
        joint = None  # (start-tree index, goal-tree index) of the meeting vertex
        if float(np.abs(goal_q - start_tree.vertices[0]).max()) <= self._tiny():
            joint = self._join_at_start(start_tree, counts)
            if joint is not None:
                status = PlanStatus.SUCCESS
        trees = (start_tree, goal_tree)
        while joint is None:
            progress.n_samples = counts.n_samples
            progress.tree_size = len(start_tree) + len(goal_tree)
            status = term.check(progress)
            if status is not None:
                break
            target = space.target(self._random_point())
            if target is None:
                counts.n_projection_failures += 1
            else:
                a, b = trees
                step = extender.extend(a, target)
                if step.state is not Extension.TRAPPED:
                    q_new = a.vertices[step.index].copy()
                    reply = self._connect(extender, b, q_new, term, progress)
                    if reply.state is Extension.REACHED:
                        i, j = step.index, reply.index
                        joint = (i, j) if a is start_tree else (j, i)
                        status = PlanStatus.SUCCESS
            progress.iterations += 1
            trees = trees[::-1]
        stopped_by = None
        if joint is not None:
            s_idx, g_idx = joint
            head = start_tree.vertices[start_tree.path_to_root(s_idx)[::-1]]
            tail = goal_tree.vertices[goal_tree.path_to_root(g_idx)[1:]]  # the meeting vertex once
            path_np = np.concatenate([head, tail])
            end, gdist = "connected", 0.0
        else:
            best = self._closest(start_tree)
            path_np = start_tree.vertices[start_tree.path_to_root(best)[::-1]]
            end, gdist = "not reached", goal.distance(path_np[-1].copy(), space)
            if approximate and best != 0:
                status, stopped_by = PlanStatus.APPROXIMATE_SOLUTION, status
        ns = len(start_tree)
        vertices = torch.from_numpy(np.concatenate([start_tree.vertices, goal_tree.vertices]))
        parents = start_tree.parents + [k + ns if k >= 0 else -1 for k in goal_tree.parents]
        path = torch.from_numpy(path_np.copy())
        metrics = PlanMetrics(
            path_length=len(path),
            n_samples=counts.n_samples,
            tree_size=len(vertices),
            n_invalid=counts.n_invalid,
            smoothness=smoothness_nrmse(path),
            iterations=progress.iterations,
            n_projection_failures=counts.n_projection_failures,
            n_degenerate=counts.n_degenerate,
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=counts.eval_time,
        )
        return self._finish(
            PlanResult(
                status=status,
                path=path,
                vertices=vertices,
                parents=torch.tensor(parents, dtype=torch.long),
                goal_distance=gdist,
                metrics=metrics,
                invalid_reasons=counts.reasons,
                planner=self.name,
                end=end,
                stopped_by=stopped_by,
            )
        )

    def _join_at_start(self, start_tree: Tree, counts: Counters) -> tuple[int, int] | None:
        """The start is the goal: one hold evaluated (start to itself) must be valid and pass
        the arrival check; the path is the start alone."""
        q = start_tree.vertices[0]
        counts.n_samples += 1
        ev = evaluate_guarded(
            self.evaluator, torch.from_numpy(q[None].copy()), torch.from_numpy(q[None].copy())
        )
        counts.eval_time += ev.seconds
        why = ev.reasons[0] if not ev.flags[0] else self.problem.goal.check_arrival(ev.result)
        if why != "ok":
            counts.invalid(f"goal arrival: {why}")
            return None
        return 0, 0

    def _closest(self, tree: Tree) -> int:
        """The start-tree vertex of least goal lower bound (the end of an unsuccessful path)."""
        goal, space = self.problem.goal, self.space
        bounds = [goal.lower_bound(q.copy(), space) for q in tree.vertices]
        return int(np.argmin(bounds))


class RRTConnect(BidirectionalPlanner, RRT):
    """cRRT-Connect: RRT-Connect in cRRT's space (weighted metric, straight segments).

    Args:
        problem: start, goal (a configuration), bounds.
        evaluator: judges each expansion in the direction of motion.
        config: step size, budgets, weights, norm, seed (``goal_bias`` unused).
        stream: the random stream (default: seeded by ``config.seed``).
        space: the space (default: cRRT's).
    """

    name = "cRRT-Connect"

    def __init__(self, problem, evaluator, config=None, stream=None, space=None):
        super().__init__(problem, evaluator, config, stream, space)
        self._check_goal()


class ManifoldRRTConnect(BidirectionalPlanner, ManifoldRRT):
    """mRRT-Connect: RRT-Connect on a learned manifold (projected targets, geodesic steps).

    Args:
        problem: start, goal (a configuration on the manifold), bounds.
        evaluator: judges each expansion in the direction of motion.
        model: the learned manifold.
        config: planner, projection and snake settings (``goal_bias`` unused).
        stream: the random stream (default: seeded by ``config.seed``).
        space: the manifold space (default: the LSML space of ``model``).
    """

    name = "mRRT-Connect"

    def __init__(self, problem, evaluator, model, config=None, stream=None, space=None):
        super().__init__(problem, evaluator, model, config, stream, space)
        self._check_goal()
