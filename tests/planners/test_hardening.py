"""Fault injection: hostile evaluators, hung evaluations, overflowing boxes, degenerate steps."""

import threading
import time

import pytest
import torch

from planners import (
    RRT,
    EvaluationResult,
    FreeEvaluator,
    InvalidProblemError,
    ManifoldRRT,
    ManifoldRRTConfig,
    PlanningProblem,
    PlanStatus,
    RRTConfig,
    TimeoutEvaluator,
)
from planners.base import DEGENERATE_RTOL


def line_problem(tol=0.05):
    return PlanningProblem(
        torch.tensor([0.0]), torch.tensor([1.0]), torch.tensor([-1.0]), torch.tensor([2.0]), tol
    )


class Writes:
    """Valid, but scribbles over the tensors it is given."""

    def evaluate(self, q_from, q_to):
        q_from.fill_(7.0)
        q_to.fill_(-7.0)
        return EvaluationResult(torch.ones(len(q_from), dtype=torch.bool), ["ok"] * len(q_from))


def test_evaluator_cannot_write_into_the_tree(problem, model):
    res = RRT(line_problem(), Writes(), RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.success
    torch.testing.assert_close(
        res.path[:, 0], torch.tensor([0.0, 0.3, 0.6, 0.9, 1.0], dtype=torch.float64)
    )
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=10, seed=1)
    res = ManifoldRRT(problem, Writes(), model, cfg).solve()
    assert torch.equal(res.vertices[0], problem.start) and torch.equal(res.path[0], problem.start)
    assert float(res.vertices.abs().max()) < 2


class Slow:
    def __init__(self, seconds):
        self.seconds = seconds

    def evaluate(self, q_from, q_to):
        time.sleep(self.seconds)
        return EvaluationResult(torch.ones(len(q_from), dtype=torch.bool), ["ok"] * len(q_from))


def test_time_budget_stops_the_run():
    cfg = RRTConfig(step_size=0.01, goal_bias=1.0, max_iterations=10_000, max_time_s=0.1)
    res = RRT(line_problem(), Slow(0.2), cfg).solve()
    assert res.status is PlanStatus.TIME_LIMIT
    assert 1 <= res.metrics.iterations <= 2


class Hangs:
    """Never returns until released."""

    def __init__(self):
        self.release = threading.Event()
        self.calls = 0

    def evaluate(self, q_from, q_to):
        self.calls += 1
        self.release.wait()
        return EvaluationResult(torch.ones(len(q_from), dtype=torch.bool), ["ok"] * len(q_from))


def test_timeout_evaluator_counts_a_hung_evaluation_invalid():
    hang = Hangs()
    try:
        ev = TimeoutEvaluator(hang, timeout_s=0.05)
        cfg = RRTConfig(step_size=0.3, goal_bias=1.0, max_iterations=3)
        res = RRT(line_problem(), ev, cfg).solve()
        assert res.status is PlanStatus.ITERATION_LIMIT
        assert res.invalid_reasons == {"evaluator timed out after 0.05 s": 3}
        assert ev.n_timeouts == 3 and hang.calls == 3
    finally:
        hang.release.set()


def test_timeout_evaluator_passes_results_and_errors_through():
    ev = TimeoutEvaluator(FreeEvaluator(), timeout_s=5.0)
    res = RRT(line_problem(), ev, RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.success and ev.n_timeouts == 0

    class Raises:
        def evaluate(self, q_from, q_to):
            raise RuntimeError("boom")

    res = RRT(line_problem(), TimeoutEvaluator(Raises(), 5.0), RRTConfig(max_iterations=2)).solve()
    assert res.invalid_reasons == {"evaluator raised RuntimeError: boom": 2}


def test_overflowing_box_is_refused():
    big = 1.7e308
    with pytest.raises(InvalidProblemError, match=r"upper\[0\] - lower\[0\] overflows to inf"):
        PlanningProblem(
            torch.zeros(2), torch.ones(2), torch.full((2,), -big), torch.full((2,), big), 0.1
        )


class BadReasons:
    def evaluate(self, q_from, q_to):
        return EvaluationResult(torch.zeros(len(q_from), dtype=torch.bool), reasons=5)


class RaisingValid:
    class Result:
        reasons = ["ok"]

        @property
        def valid(self):
            raise KeyError("no verdict")

    def evaluate(self, q_from, q_to):
        return self.Result()


class ValidArrayRaises:
    class Arr:
        def __array__(self, *a, **k):
            raise RuntimeError("unreadable")

    def evaluate(self, q_from, q_to):
        return EvaluationResult(self.Arr(), ["ok"])


@pytest.mark.parametrize(
    "ev, reason",
    [
        (BadReasons(), "invalid"),
        (RaisingValid(), "evaluator's valid raised KeyError: 'no verdict'"),
        (ValidArrayRaises(), "evaluator's valid raised RuntimeError: unreadable"),
    ],
)
def test_guard_survives_unreadable_results(ev, reason):
    res = RRT(line_problem(), ev, RRTConfig(step_size=0.3, max_iterations=4)).solve()
    assert res.metrics.n_invalid == res.metrics.n_samples == 4
    assert res.invalid_reasons == {reason: 4}


def test_degenerate_step_is_relative_to_the_step_size():
    """Steps of 1e-13 are real steps when dx is 1e-13 (the old absolute 1e-12 dropped them);
    a step to a target on a vertex is degenerate whatever dx."""
    dx = 1e-13
    res = RRT(
        line_problem(), FreeEvaluator(), RRTConfig(step_size=dx, goal_bias=1.0, max_iterations=5)
    ).solve()
    assert res.metrics.n_degenerate == 0 and res.metrics.tree_size == 6
    assert float(res.vertices[-1, 0]) == pytest.approx(5 * dx, rel=1e-9)
    assert DEGENERATE_RTOL * dx < dx


@pytest.mark.parametrize("planner", ["cRRT", "mRRT"])
def test_a_step_far_larger_than_the_box_still_reaches_the_goal(problem, model, planner):
    """A step of 1e9 once made every real step "degenerate" (the threshold scaled with it):
    the tree never grew and nothing said why."""
    ev = FreeEvaluator()
    if planner == "cRRT":
        res = RRT(problem, ev, RRTConfig(step_size=1e9, max_iterations=300, seed=0)).solve()
    else:
        cfg = ManifoldRRTConfig(step_size=1e9, max_iterations=300, seed=0)
        res = ManifoldRRT(problem, ev, model, cfg).solve()
    assert res.status is PlanStatus.SUCCESS, res.stop_reason
    assert res.metrics.n_degenerate == 0


class Refuses:
    """Every expansion invalid, for a named reason."""

    def evaluate(self, q_from, q_to):
        n = len(q_from)
        return EvaluationResult(torch.zeros(n, dtype=torch.bool), ["blocked"] * n)


def test_a_run_that_adds_no_vertex_says_why():
    res = RRT(line_problem(), Refuses(), RRTConfig(step_size=0.3, max_iterations=40)).solve()
    assert res.metrics.tree_size == 1 and not res.success
    assert res.stop_reason == (
        "no progress: stopped at the iteration limit (40) without adding a vertex; "
        f"{res.metrics.n_invalid} expansions were invalid (blocked)"
    )

