"""Paths end at the goal: the connection from the vertex that met the tolerance to the goal
configuration, judged like any edge, and the search that goes on when it fails."""

import numpy as np
import pytest
import torch

from planners import (
    RRT,
    ConfigurationGoal,
    EvaluationResult,
    FreeEvaluator,
    ManifoldRRT,
    ManifoldRRTConfig,
    PlanningProblem,
    RRTConfig,
)
from torchmanifold import Projection


def line(goal=1.0, tol=0.25):
    return PlanningProblem(
        torch.tensor([0.0]), torch.tensor([goal]), torch.tensor([-2.0]), torch.tensor([2.0]), tol
    )


class RefuseArrivals:
    """Refuses the first ``n`` edges that end exactly on the goal; counts every call."""

    def __init__(self, goal, n):
        self.goal, self.n, self.calls = np.asarray(goal, float), n, 0

    def evaluate(self, q_from, q_to):
        self.calls += 1
        ok = []
        for q in q_to.numpy():
            at_goal = np.array_equal(q, self.goal)
            ok.append(not (at_goal and self.n > 0))
            self.n -= at_goal
        return EvaluationResult(torch.tensor(ok), ["ok" if v else "blocked" for v in ok])


def test_crrt_path_ends_on_the_goal():
    p = line(goal=0.97, tol=0.25)
    res = RRT(p, FreeEvaluator(), RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.success and res.end == "connected"
    assert abs(float(res.path[-1, 0]) - 0.97) <= 1e-9, res.path[-1]
    assert res.goal_distance == 0.0
    assert res.metrics.n_connections == 1 and res.metrics.n_connection_failures == 0


def test_failed_connection_keeps_searching():
    """The first two arrivals are refused: the run records them and still ends on the goal."""
    p = line(goal=0.97, tol=0.25)
    ev = RefuseArrivals([0.97], n=2)
    res = RRT(p, ev, RRTConfig(step_size=0.3, goal_bias=0.5, seed=3)).solve()
    assert res.success and res.end == "connected", (res.status, res.end)
    # a goal sample steered onto the goal is refused in the loop, an arrival in a connection
    m, why = res.metrics, res.invalid_reasons
    assert m.n_connection_failures >= 1 and m.n_connections == m.n_connection_failures + 1, m
    assert why["goal connection: blocked"] == m.n_connection_failures
    assert why["goal connection: blocked"] + why["blocked"] == 2, why
    assert float(res.path[-1, 0]) == 0.97
    # the refused connections left no vertex on the goal in the tree but the last
    on_goal = (res.vertices[:, 0] == 0.97).nonzero()[:, 0].tolist()
    assert on_goal == [res.metrics.tree_size - 1], on_goal


def test_arrival_check_refuses_and_run_fails():
    """A goal whose arrival check refuses everything: no success, the end says why."""
    goal = ConfigurationGoal([0.97], 0.25, arrival=lambda ev: "wrong support: left")
    p = PlanningProblem(torch.tensor([0.0]), goal, torch.tensor([-2.0]), torch.tensor([2.0]))
    res = RRT(p, FreeEvaluator(), RRTConfig(step_size=0.3, max_iterations=40, seed=0)).solve()
    assert not res.success and res.end == "connection failed"
    assert res.invalid_reasons["goal connection: wrong support: left"] >= 1
    assert res.metrics.n_connection_failures >= 1


def test_arrival_check_sees_the_evaluators_result():
    seen = []

    def arrival(ev):
        seen.append(ev)
        return "ok"

    goal = ConfigurationGoal([0.97], 0.25, arrival=arrival)
    p = PlanningProblem(torch.tensor([0.0]), goal, torch.tensor([-2.0]), torch.tensor([2.0]))
    res = RRT(p, FreeEvaluator(), RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.success and len(seen) == 1 and isinstance(seen[0], EvaluationResult)


def test_connection_longer_than_a_step_is_walked_in_steps():
    """Tolerance 3 steps: the connection walks 0.3-steps to the goal, each one evaluated."""
    p = line(goal=1.0, tol=0.9)
    res = RRT(p, FreeEvaluator(), RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.success and res.end == "connected"
    steps = np.abs(np.diff(res.path[:, 0].numpy()))
    assert steps.max() <= 0.3 + 1e-12, steps
    assert float(res.path[-1, 0]) == 1.0


@pytest.mark.parametrize("seed", [1, 2])
def test_mrrt_path_ends_on_the_goal_along_the_manifold(problem, model, cap_evaluator, seed):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=2000, seed=seed)
    res = ManifoldRRT(problem, cap_evaluator(), model, cfg).solve()
    assert res.success and res.end == "connected", (res.status, res.end)
    err = float((res.path[-1] - problem.goal_configuration).abs().max())
    assert err <= 1e-9, err
    proj = Projection(model)(res.path[:-1])  # the goal itself was checked on construction
    assert float(proj.distance.max()) < 1e-2, proj.distance.max()
    again = ManifoldRRT(problem, cap_evaluator(), model, cfg).solve()
    assert torch.equal(again.path, res.path) and torch.equal(again.vertices, res.vertices)
