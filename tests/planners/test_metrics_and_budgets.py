"""Metrics against hand-computed cases; budgets; the evaluator guard."""

import math

import pytest
import torch

from planners import (
    RRT,
    EvaluationResult,
    FreeEvaluator,
    PlanningProblem,
    PlanStatus,
    RRTConfig,
    smoothness_nrmse,
)


def line_problem(tol=0.05):
    return PlanningProblem(
        torch.tensor([0.0]), torch.tensor([1.0]), torch.tensor([-1.0]), torch.tensor([2.0]), tol
    )


class Wall:
    """Invalid whenever the expansion ends beyond 0.65."""

    def evaluate(self, q_from, q_to):
        ok = q_to[:, 0] <= 0.65
        return EvaluationResult(ok, ["ok" if v else "wall" for v in ok.tolist()])


def test_goal_only_sampling_counts():
    """Goal bias 1, dx 0.3, free space: vertices 0, .3, .6, .9, 1.0 (hand-computed)."""
    res = RRT(line_problem(), FreeEvaluator(), RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.status is PlanStatus.SUCCESS
    torch.testing.assert_close(
        res.path[:, 0], torch.tensor([0.0, 0.3, 0.6, 0.9, 1.0], dtype=torch.float64)
    )
    m = res.metrics
    assert (m.path_length, m.tree_size, m.n_samples, m.n_invalid, m.iterations) == (5, 5, 4, 0, 4)


def test_sample_budget_and_invalid_counts():
    """Beyond 0.65 every expansion fails: 2 valid, then 3 invalid until 5 samples are spent."""
    cfg = RRTConfig(step_size=0.3, goal_bias=1.0, max_samples=5)
    res = RRT(line_problem(), Wall(), cfg).solve()
    assert res.status is PlanStatus.SAMPLE_LIMIT
    m = res.metrics
    assert (m.tree_size, m.n_samples, m.n_invalid) == (3, 5, 3)
    assert res.invalid_reasons == {"wall": 3}
    assert res.path[-1, 0].item() == pytest.approx(0.6)  # the vertex nearest the goal
    assert res.goal_distance == pytest.approx(0.4)


def test_iteration_budget():
    res = RRT(
        line_problem(), Wall(), RRTConfig(step_size=0.3, goal_bias=1.0, max_iterations=7)
    ).solve()
    assert res.status is PlanStatus.ITERATION_LIMIT
    assert res.metrics.iterations == 7


def test_start_within_tolerance_succeeds_at_once():
    """No iteration: the start meets the tolerance and one judged step connects it to the goal."""
    p = PlanningProblem(
        torch.tensor([0.0]), torch.tensor([0.01]), torch.tensor([-1.0]), torch.tensor([1.0]), 0.05
    )
    res = RRT(p, FreeEvaluator()).solve()
    m = res.metrics
    assert res.success and res.end == "connected"
    assert (m.iterations, m.tree_size, m.n_samples, m.n_connections) == (0, 2, 1, 1)
    assert res.path[-1].tolist() == [0.01]


def test_smoothness_of_a_cubic_is_zero():
    s = torch.linspace(0, 1, 20, dtype=torch.float64)
    path = torch.stack([s**3 - s, 2 * s**2, torch.zeros_like(s)], 1)
    assert smoothness_nrmse(path) == pytest.approx(0.0, abs=1e-12)


def test_smoothness_hand_computed():
    """Five points (0,0,0,0,1): the residual of the cubic fit is the degree-4 discrete
    orthogonal polynomial (1,-4,6,-4,1)/70, so RMSE = 1/sqrt(350); the range is 1."""
    path = torch.tensor([[0.0], [0.0], [0.0], [0.0], [1.0]])
    assert smoothness_nrmse(path) == pytest.approx(1 / math.sqrt(350), rel=1e-10)


def test_smoothness_normalisation_by_scale():
    path = torch.tensor([[0.0], [0.0], [0.0], [0.0], [1.0]])
    assert smoothness_nrmse(path, scale=torch.tensor([4.0])) == pytest.approx(0.25 / math.sqrt(350))


def test_weighted_metric():
    p = PlanningProblem(torch.zeros(2), torch.ones(2), -torch.ones(2), 2 * torch.ones(2), 0.01)
    rrt = RRT(p, FreeEvaluator(), RRTConfig(weights=(1.0, 3.0)))
    assert float(rrt.distance(torch.tensor([1.0, 1.0]), torch.zeros(2))) == pytest.approx(4.0)
    rrt2 = RRT(p, FreeEvaluator(), RRTConfig(weights=(1.0, 3.0), norm=2))
    assert float(rrt2.distance(torch.tensor([1.0, 1.0]), torch.zeros(2))) == pytest.approx(10**0.5)


def test_euclidean_steps_have_length_dx():
    p = PlanningProblem(torch.zeros(3), torch.ones(3), -torch.ones(3), 2 * torch.ones(3), 0.01)
    res = RRT(
        p, FreeEvaluator(), RRTConfig(step_size=0.2, goal_bias=1.0, norm=2, max_iterations=3)
    ).solve()
    steps = (res.vertices[1:] - res.vertices[:-1]).norm(dim=1)
    torch.testing.assert_close(steps, torch.full((3,), 0.2, dtype=torch.float64))


class Raises:
    def evaluate(self, q_from, q_to):
        raise RuntimeError("simulator crashed")


class ReturnsNaN:
    def evaluate(self, q_from, q_to):
        return EvaluationResult(torch.full((len(q_from),), float("nan")), ["?"] * len(q_from))


class WrongShape:
    def evaluate(self, q_from, q_to):
        return EvaluationResult(torch.ones(3, dtype=torch.bool), [])


@pytest.mark.parametrize(
    "ev, reason",
    [
        (Raises(), "evaluator raised RuntimeError: simulator crashed"),
        (ReturnsNaN(), "evaluator returned NaN"),
        (WrongShape(), "evaluator returned valid of shape (3,), expected (1,)"),
    ],
)
def test_faulty_evaluator_counts_invalid(ev, reason):
    res = RRT(line_problem(), ev, RRTConfig(step_size=0.3, max_iterations=10)).solve()
    assert res.metrics.n_invalid == res.metrics.n_samples == 10
    assert res.invalid_reasons == {reason: 10}
    assert res.metrics.tree_size == 1
