"""cRRT-Connect and mRRT-Connect on the learned sphere: paths end on the goal, edges are valid in
the direction of motion, runs repeat."""

import numpy as np
import pytest
import torch

from planners import (
    EvaluationResult,
    Goal,
    ManifoldRRT,
    ManifoldRRTConfig,
    ManifoldRRTConnect,
    PlanningProblem,
    PlanStatus,
    RRTConfig,
    RRTConnect,
)
from planners.exceptions import InvalidProblemError


class OneWay:
    """The cap obstacle plus a one-way street: a motion may lower the native y coordinate by at
    most ``slack``, so an edge judged in the wrong direction is refused when re-judged."""

    def __init__(self, cap, sphere, slack=0.02):
        self.cap, self.sphere, self.slack = cap, sphere, slack

    def evaluate(self, q_from, q_to):
        res = self.cap.evaluate(q_from, q_to)
        y0 = (q_from @ self.sphere.embedding)[:, 1]
        y1 = (q_to @ self.sphere.embedding)[:, 1]
        back = y1 < y0 - self.slack
        valid = res.valid & ~back
        reasons = ["backward" if bool(b) else r for b, r in zip(back, res.reasons, strict=True)]
        return EvaluationResult(valid, reasons)


def _check_path(res, problem, evaluator):
    assert res.status is PlanStatus.SUCCESS, (res.stop_reason, res.metrics)
    assert res.end == "connected"
    goal = torch.as_tensor(problem.goal.configuration())
    err = float((res.path[-1] - goal).abs().max())
    assert err <= 1e-9, err
    assert torch.equal(res.path[0], problem.start)
    p = res.path
    ev = evaluator.evaluate(p[:-1], p[1:])
    bad = [r for v, r in zip(ev.valid, ev.reasons, strict=True) if not bool(v)]
    assert not bad, bad


@pytest.fixture(scope="module")
def one_way(cap_evaluator, sphere):
    return lambda: OneWay(cap_evaluator(), sphere)


def test_crrt_connect_path_valid_in_its_direction(problem, one_way):
    cfg = RRTConfig(step_size=0.3, max_iterations=20000, seed=1)
    res = RRTConnect(problem, one_way(), cfg).solve()
    _check_path(res, problem, one_way())
    assert res.invalid_reasons["backward"] > 0  # the one-way street did refuse edges
    assert res.metrics.tree_size == len(res.vertices) == len(res.parents)
    assert int((res.parents == -1).sum()) == 2  # two roots: start and goal


def test_mrrt_connect_path_valid_in_its_direction(problem, model, one_way):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=2000, seed=1)
    res = ManifoldRRTConnect(problem, one_way(), model, cfg).solve()
    _check_path(res, problem, one_way())


def test_mrrt_connect_needs_fewer_samples_than_mrrt(problem, model, cap_evaluator):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=2000, seed=1)
    one = ManifoldRRT(problem, cap_evaluator(), model, cfg).solve()
    two = ManifoldRRTConnect(problem, cap_evaluator(), model, cfg).solve()
    assert one.success and two.success
    assert two.metrics.n_samples < one.metrics.n_samples, (
        two.metrics.n_samples,
        one.metrics.n_samples,
    )


def test_same_seed_same_tree_and_path(problem, model, cap_evaluator):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=300, seed=5)
    a = ManifoldRRTConnect(problem, cap_evaluator(), model, cfg).solve()
    b = ManifoldRRTConnect(problem, cap_evaluator(), model, cfg).solve()
    assert torch.equal(a.vertices, b.vertices) and torch.equal(a.parents, b.parents)
    assert torch.equal(a.path, b.path)
    c = RRTConnect(problem, cap_evaluator(), RRTConfig(step_size=0.3, seed=5)).solve()
    d = RRTConnect(problem, cap_evaluator(), RRTConfig(step_size=0.3, seed=5)).solve()
    assert torch.equal(c.path, d.path) and torch.equal(c.vertices, d.vertices)


def test_goal_tree_edges_judged_toward_the_goal(problem, one_way):
    """Every goal-tree edge re-judges valid from child to parent (the direction of motion)."""
    res = RRTConnect(problem, one_way(), RRTConfig(step_size=0.3, seed=3)).solve()
    assert res.success
    roots = (res.parents == -1).nonzero().flatten().tolist()
    g0 = roots[1]
    child = torch.arange(g0 + 1, len(res.parents))
    v = res.vertices
    ev = one_way().evaluate(v[child], v[res.parents[child]])
    assert bool(ev.valid.all())


def test_sample_budget_stops_the_run(problem, cap_evaluator):
    cfg = RRTConfig(step_size=0.01, max_samples=25, seed=0)
    res = RRTConnect(problem, cap_evaluator(), cfg).solve()
    assert res.status is PlanStatus.SAMPLE_LIMIT
    assert res.metrics.n_samples == 25
    assert res.end == "not reached"
    assert torch.equal(res.path[0], problem.start)


def test_start_on_goal_is_a_one_vertex_path(problem, cap_evaluator):
    p = PlanningProblem(problem.start, problem.start.clone(), problem.lower, problem.upper, 0.1)
    res = RRTConnect(p, cap_evaluator(), RRTConfig()).solve()
    assert res.success and len(res.path) == 1 and res.metrics.n_samples == 1


class _Region(Goal):
    def distance(self, q, space):
        return float(abs(q[0]))

    def sample(self, rng):
        return np.zeros(10)


def test_goal_region_without_configuration_is_refused(problem, cap_evaluator):
    p = PlanningProblem(problem.start, _Region(0.1), problem.lower, problem.upper)
    with pytest.raises(InvalidProblemError, match="cRRT-Connect needs a goal with one config"):
        RRTConnect(p, cap_evaluator())
