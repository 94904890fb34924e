"""Bad problems and settings raise PlannerError subclasses naming the value."""

import pytest
import torch

from planners import (
    RRT,
    FreeEvaluator,
    InvalidConfigError,
    InvalidProblemError,
    ManifoldRRT,
    PlannerError,
    PlanningProblem,
    RRTConfig,
)


def make(**kw):
    args = dict(
        start=torch.zeros(3),
        goal=torch.ones(3) * 0.5,
        lower=-torch.ones(3),
        upper=torch.ones(3),
        tolerance=0.1,
    )
    args.update(kw)
    return PlanningProblem(**args)


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (
            dict(start=torch.tensor([0.0, 2.0, 0.0])),
            r"start is outside the bounds at start\[1\]: 2 not in \[-1, 1\]",
        ),
        (dict(goal=torch.tensor([0.0, 0.0, -3.0])), r"goal is outside the bounds at goal\[2\]"),
        (dict(goal=torch.zeros(4)), r"goal must have shape \(3,\); got \(4,\)"),
        (dict(start=torch.tensor([0.0, float("nan"), 0.0])), r"start\[1\] is not finite: nan"),
        (dict(tolerance=-1.0), r"tolerance must be a finite number > 0; got -1.0"),
        (dict(lower=torch.ones(3)), r"lower\[0\]=1 must be < upper\[0\]=1"),
        (dict(start=torch.zeros(3, 1)), r"start must have shape \(D,\)"),
    ],
)
def test_bad_problem(kw, pattern):
    with pytest.raises(InvalidProblemError, match=pattern):
        make(**kw)


def test_named_coordinates_in_messages():
    with pytest.raises(InvalidProblemError, match=r"at knee: 2 not in"):
        make(start=torch.tensor([0.0, 0.0, 2.0]), names=("hip", "ankle", "knee"))


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (dict(step_size=-0.1), r"step_size must be a finite number > 0; got -0.1"),
        (dict(step_size=0.0), r"step_size .* got 0.0"),
        (dict(goal_bias=1.5), r"goal_bias must be in \[0, 1\]; got 1.5"),
        (dict(goal_bias=-0.1), r"goal_bias must be in \[0, 1\]; got -0.1"),
        (dict(max_iterations=0), r"max_iterations must be an integer >= 1; got 0"),
        (dict(max_samples=0), r"max_samples must be an integer >= 1; got 0"),
        (dict(weights=(1.0, -2.0)), r"weights\[1\] must be a finite number > 0; got -2.0"),
        (dict(norm=3), r"norm must be 1 or 2; got 3"),
    ],
)
def test_bad_config(kw, pattern):
    with pytest.raises(InvalidConfigError, match=pattern):
        RRTConfig(**kw)


def test_weights_dimension():
    with pytest.raises(InvalidConfigError, match="weights must have D=3 entries; got 2"):
        RRT(make(), FreeEvaluator(), RRTConfig(weights=(1.0, 1.0)))


def test_evaluator_without_evaluate():
    with pytest.raises(InvalidConfigError, match="evaluator must have an evaluate"):
        RRT(make(), object())


def test_mrrt_dimension_mismatch(model):
    with pytest.raises(InvalidProblemError, match="model has D=10 but the problem has D=3"):
        ManifoldRRT(make(), FreeEvaluator(), model)


def test_mrrt_start_off_manifold(model, problem):
    p = PlanningProblem(
        problem.start * 0.5, problem.goal, problem.lower, problem.upper, problem.tolerance
    )
    with pytest.raises(InvalidProblemError, match=r"start is 0\.\d+ from the learned manifold"):
        ManifoldRRT(p, FreeEvaluator(), model)


def test_errors_share_base():
    assert issubclass(InvalidProblemError, PlannerError) and issubclass(
        InvalidConfigError, PlannerError
    )
