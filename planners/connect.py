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
from collections import Counter
from enum import Enum

import numpy as np
import torch

from .base import DEGENERATE_RTOL, _Connection
from .evaluation import evaluate_guarded
from .exceptions import InvalidProblemError
from .manifold_rrt import ManifoldRRT
from .metrics import smoothness_nrmse
from .result import PlanMetrics, PlanResult, PlanStatus
from .rrt import RRT

MAX_STEP_FACTOR = _Connection.MAX_STEP_FACTOR
"""A CONNECT step may take at most ``MAX_STEP_FACTOR * ceil(d / dx) + 1`` extensions for a
first distance d (the goal connection's own bound, :class:`planners.base._Connection`)."""


class Tree:
    """A tree of configurations: a growing vertex buffer, parents and paths to the root.

    Args:
        root: (D,) the root configuration.
        toward_root: whether the robot moves toward the root along this tree's edges (the
            goal tree): then an edge is judged child -> parent, else parent -> child.
    """

    def __init__(self, root: np.ndarray, toward_root: bool) -> None:
        self._verts = np.empty((256, len(root)))
        self._verts[0] = root
        self.parents: list[int] = [-1]
        self.toward_root = toward_root

    def __len__(self) -> int:
        return len(self.parents)

    @property
    def vertices(self) -> np.ndarray:
        """(V, D) the vertices in insertion order (a view of the buffer: do not write)."""
        return self._verts[: len(self.parents)]

    def add(self, q: np.ndarray, parent: int) -> int:
        """Append q (D,) as a child of vertex ``parent``; returns its index."""
        n = len(self.parents)
        if n == len(self._verts):
            self._verts = np.concatenate([self._verts, np.empty_like(self._verts)])
        self._verts[n] = q
        self.parents.append(parent)
        return n

    def path_to_root(self, i: int) -> list[int]:
        """Vertex indices from i to the root, both included."""
        out = [i]
        while self.parents[out[-1]] >= 0:
            out.append(self.parents[out[-1]])
        return out


class Extension(str, Enum):
    """The outcome of one :meth:`BidirectionalPlanner._extend` (OMPL's GrowState)."""

    TRAPPED = "trapped"
    ADVANCED = "advanced"
    REACHED = "reached"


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

    def _extend(self, tree: Tree, target: np.ndarray, stats: dict) -> tuple[Extension, int]:
        """One step of ``tree`` toward ``target`` (D,), judged in the tree's direction.

        Returns:
            The outcome and the index of the new vertex (-1 when trapped).
        """
        space, dx = self.space, self.config.step_size
        nodes = tree.vertices
        near = space.nearest(target, nodes)
        reached = near.distance <= dx
        stats["distance"] = near.distance
        q_near = nodes[near.index]
        q_new = target.copy() if reached else space.steer(near, nodes, target, dx)
        if float(np.abs(q_new - q_near).max()) <= stats["tiny"]:
            stats["n_degenerate"] += 1
            return Extension.TRAPPED, -1
        stats["n_samples"] += 1
        if bool(((q_new < self._lower) | (q_new > self._upper)).any()):
            stats["n_invalid"] += 1
            stats["reasons"]["outside bounds"] += 1
            return Extension.TRAPPED, -1
        a, b = (q_new, q_near) if tree.toward_root else (q_near, q_new)
        ev = evaluate_guarded(  # copies: the evaluator cannot write into the tree
            self.evaluator, torch.from_numpy(a[None].copy()), torch.from_numpy(b[None].copy())
        )
        stats["eval_time"] += ev.seconds
        if not bool(ev.valid[0]):
            stats["n_invalid"] += 1
            stats["reasons"][ev.reasons[0]] += 1
            return Extension.TRAPPED, -1
        if tree.toward_root and near.index == 0:  # this edge arrives at the goal
            why = self.problem.goal.check_arrival(ev.result)
            if why != "ok":
                stats["n_invalid"] += 1
                stats["reasons"][f"goal arrival: {why}"] += 1
                return Extension.TRAPPED, -1
        i = tree.add(q_new, near.index)
        return (Extension.REACHED if reached else Extension.ADVANCED), i

    def _connect(self, tree: Tree, target: np.ndarray, stats: dict) -> tuple[Extension, int]:
        """Extend ``tree`` toward ``target`` until trapped or reached (the CONNECT step).

        A connection that needs more than ``MAX_STEP_FACTOR * ceil(d / dx) + 1`` steps for a
        first distance d is not converging and counts as trapped, as does one that meets the
        sample or time budget."""
        dx, deadline, steps, max_steps = self.config.step_size, stats["deadline"], 0, None
        while True:
            if self._out_of_samples(stats) or (
                deadline is not None and time.perf_counter() > deadline
            ):
                return Extension.TRAPPED, -1
            state, i = self._extend(tree, target, stats)
            if max_steps is None:
                max_steps = MAX_STEP_FACTOR * math.ceil(stats["distance"] / dx) + 1
            steps += 1
            if state is not Extension.ADVANCED or steps >= max_steps:
                return (Extension.TRAPPED, -1) if state is Extension.ADVANCED else (state, i)

    def _out_of_samples(self, stats: dict) -> bool:
        cap = self.config.max_samples
        return cap is not None and stats["n_samples"] >= cap

    def solve(self) -> PlanResult:
        """Grow both trees until they join or a budget runs out.

        Returns:
            A :class:`PlanResult`; ``status`` says whether the goal was reached.
        """
        cfg, p, space, goal = self.config, self.problem, self.space, self.problem.goal
        t0 = time.perf_counter()
        goal_q = self._check_goal()
        deadline = None if cfg.max_time_s is None else t0 + cfg.max_time_s
        start_tree = Tree(p.start.numpy().copy(), toward_root=False)
        goal_tree = Tree(goal_q.copy(), toward_root=True)
        stats = {
            "tiny": DEGENERATE_RTOL * min(cfg.step_size, float(self._span.max())),
            "n_samples": 0,
            "n_invalid": 0,
            "n_degenerate": 0,
            "eval_time": 0.0,
            "reasons": Counter(),
            "deadline": deadline,
            "distance": 0.0,
        }
        n_proj_fail = iters = 0
        status = PlanStatus.ITERATION_LIMIT
        joint = None  # (start-tree index, goal-tree index) of the meeting vertex
        if float(np.abs(goal_q - start_tree.vertices[0]).max()) <= stats["tiny"]:
            joint = self._join_at_start(start_tree, stats)
            if joint is not None:
                status = PlanStatus.SUCCESS
        trees = (start_tree, goal_tree)
        while joint is None and iters < cfg.max_iterations:
            if self._out_of_samples(stats):
                status = PlanStatus.SAMPLE_LIMIT
                break
            if deadline is not None and time.perf_counter() > deadline:
                status = PlanStatus.TIME_LIMIT
                break
            iters += 1
            target = space.target(self._random_point())
            if target is None:
                n_proj_fail += 1
            else:
                a, b = trees
                state, i = self._extend(a, target, stats)
                if state is not Extension.TRAPPED:
                    q_new = a.vertices[i].copy()
                    state_b, j = self._connect(b, q_new, stats)
                    if state_b is Extension.REACHED:
                        joint = (i, j) if a is start_tree else (j, i)
                        status = PlanStatus.SUCCESS
                        break
            trees = trees[::-1]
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
        ns = len(start_tree)
        vertices = torch.from_numpy(np.concatenate([start_tree.vertices, goal_tree.vertices]))
        parents = start_tree.parents + [k + ns if k >= 0 else -1 for k in goal_tree.parents]
        path = torch.from_numpy(path_np.copy())
        metrics = PlanMetrics(
            path_length=len(path),
            n_samples=stats["n_samples"],
            tree_size=len(vertices),
            n_invalid=stats["n_invalid"],
            smoothness=smoothness_nrmse(path),
            iterations=iters,
            n_projection_failures=n_proj_fail,
            n_degenerate=stats["n_degenerate"],
            wall_time_s=time.perf_counter() - t0,
            evaluator_time_s=stats["eval_time"],
        )
        return PlanResult(
            status=status,
            path=path,
            vertices=vertices,
            parents=torch.tensor(parents, dtype=torch.long),
            goal_distance=gdist,
            metrics=metrics,
            invalid_reasons=stats["reasons"],
            planner=self.name,
            end=end,
        )

    def _join_at_start(self, start_tree: Tree, stats: dict) -> tuple[int, int] | None:
        """The start is the goal: one hold evaluated (start to itself) must be valid and pass
        the arrival check; the path is the start alone."""
        q = start_tree.vertices[0]
        stats["n_samples"] += 1
        ev = evaluate_guarded(
            self.evaluator, torch.from_numpy(q[None].copy()), torch.from_numpy(q[None].copy())
        )
        stats["eval_time"] += ev.seconds
        why = ev.reasons[0] if not bool(ev.valid[0]) else self.problem.goal.check_arrival(ev.result)
        if why != "ok":
            stats["n_invalid"] += 1
            stats["reasons"][f"goal arrival: {why}"] += 1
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
    """

    name = "cRRT-Connect"

    def __init__(self, problem, evaluator, config=None, stream=None):
        super().__init__(problem, evaluator, config, stream)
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
