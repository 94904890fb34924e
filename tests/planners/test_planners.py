"""cRRT and mRRT on a learned sphere in R^10 with an obstacle cap; reproducibility."""

import pytest
import torch

from planners import RRT, ManifoldRRT, ManifoldRRTConfig, PlanStatus, RRTConfig
from torchmanifold import Projection


@pytest.fixture(scope="module")
def mrrt_result(problem, model, cap_evaluator):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=2000, seed=1)
    return ManifoldRRT(problem, cap_evaluator(), model, cfg).solve()


@pytest.fixture(scope="module")
def crrt_result(problem, cap_evaluator):
    cfg = RRTConfig(step_size=0.3, max_iterations=20000, seed=1)
    return RRT(problem, cap_evaluator(), cfg).solve()


def test_mrrt_reaches_goal(mrrt_result, problem):
    assert mrrt_result.status is PlanStatus.SUCCESS, mrrt_result.metrics
    assert mrrt_result.goal_distance <= problem.tolerance
    assert torch.equal(mrrt_result.path[0], problem.start)


def test_mrrt_path_on_manifold(mrrt_result, model, sphere):
    proj = Projection(model)(mrrt_result.path)
    assert float(proj.distance.max()) < 1e-3 * 10, proj.distance.max()
    assert float(sphere.distance(mrrt_result.path).max()) < 0.01


def test_mrrt_path_edges_valid(mrrt_result, cap_evaluator):
    ev = cap_evaluator()
    res = ev.evaluate(mrrt_result.path[:-1], mrrt_result.path[1:])
    assert bool(res.valid.all())


def test_mrrt_tree_edges_valid(mrrt_result, cap_evaluator):
    v, par = mrrt_result.vertices, mrrt_result.parents
    res = cap_evaluator().evaluate(v[par[1:]], v[1:])
    assert bool(res.valid.all())


def test_mrrt_met_obstacle(mrrt_result):
    """The obstacle sits on the straight geodesic, so some expansions must have been refused."""
    assert mrrt_result.metrics.n_invalid > 0
    assert mrrt_result.invalid_reasons["obstacle"] == mrrt_result.metrics.n_invalid


def test_crrt_reaches_goal(crrt_result, problem):
    assert crrt_result.status is PlanStatus.SUCCESS, crrt_result.metrics
    assert crrt_result.goal_distance <= problem.tolerance


def test_crrt_edges_valid(crrt_result, cap_evaluator):
    p = crrt_result.path
    assert bool(cap_evaluator().evaluate(p[:-1], p[1:]).valid.all())


def test_crrt_steps_are_dx(crrt_result):
    v, par = crrt_result.vertices, crrt_result.parents
    step = (v[1:] - v[par[1:]]).abs().sum(1)
    assert float(step.max()) <= 0.3 + 1e-12


def test_same_seed_same_tree_and_path(problem, model, cap_evaluator):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=60, seed=5)
    a = ManifoldRRT(problem, cap_evaluator(), model, cfg).solve()
    b = ManifoldRRT(problem, cap_evaluator(), model, cfg).solve()
    assert torch.equal(a.vertices, b.vertices) and torch.equal(a.parents, b.parents)
    assert torch.equal(a.path, b.path)


def test_clear_repeats_the_run(problem, cap_evaluator):
    planner = RRT(problem, cap_evaluator(), RRTConfig(step_size=0.3, max_iterations=200, seed=2))
    a = planner.solve()
    planner.clear()
    b = planner.solve()
    assert torch.equal(a.vertices, b.vertices)


def test_different_seed_different_tree(problem, cap_evaluator):
    a = RRT(problem, cap_evaluator(), RRTConfig(step_size=0.3, max_iterations=100, seed=1)).solve()
    b = RRT(problem, cap_evaluator(), RRTConfig(step_size=0.3, max_iterations=100, seed=2)).solve()
    assert not torch.equal(a.vertices[:10], b.vertices[:10])


def test_mrrt_uses_fewer_invalid_samples_here(mrrt_result, crrt_result):
    """On this task the manifold focuses exploration (the paper's claim, on a toy)."""
    assert mrrt_result.metrics.n_invalid < crrt_result.metrics.n_invalid
