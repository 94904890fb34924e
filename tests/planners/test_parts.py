"""The planner parts: termination conditions, statuses, the extend step, shortcutting."""

import numpy as np
import pytest
import torch

from planners import (
    RRT,
    Counters,
    Extender,
    Extension,
    FreeEvaluator,
    InvalidConfigError,
    IterationLimit,
    PlanningProblem,
    PlanStatus,
    Progress,
    RegionEvaluator,
    RRTConfig,
    RRTConnect,
    SampleLimit,
    SolutionFound,
    TimeLimit,
    Tree,
    VectorSpace,
)


def _box_problem(goal=(0.9, 0.9), tol=1e-9):
    return PlanningProblem(
        start=torch.zeros(2, dtype=torch.float64),
        goal=torch.tensor(goal, dtype=torch.float64),
        lower=-torch.ones(2, dtype=torch.float64),
        upper=torch.ones(2, dtype=torch.float64),
        tolerance=tol,
    )


def test_conditions_combine_by_or_and_and():
    p = Progress(iterations=5, n_samples=2)
    assert (IterationLimit(5) | SampleLimit(9)).check(p) is PlanStatus.ITERATION_LIMIT
    assert (SampleLimit(9) | IterationLimit(5)).check(p) is PlanStatus.ITERATION_LIMIT
    assert (IterationLimit(5) & SampleLimit(9)).check(p) is None
    assert (IterationLimit(5) & SampleLimit(2)).check(p) is PlanStatus.SAMPLE_LIMIT
    assert SolutionFound().check(Progress(solved=True)) is PlanStatus.SUCCESS
    assert TimeLimit(1e-9).check(Progress(started=0.0)) is PlanStatus.TIME_LIMIT


def test_a_bad_condition_is_refused_with_its_value():
    with pytest.raises(InvalidConfigError, match="iteration limit must be an integer >= 1; got 0"):
        IterationLimit(0)
    with pytest.raises(InvalidConfigError, match="termination must be a Termination"):
        RRT(_box_problem(), FreeEvaluator(), RRTConfig()).solve(termination=5)


def test_the_default_termination_is_the_config_budgets():
    cfg = RRTConfig(step_size=0.05, goal_bias=0.0, max_iterations=40, seed=1)
    a = RRT(_box_problem(), FreeEvaluator(), cfg).solve()
    b = RRT(_box_problem(), FreeEvaluator(), cfg).solve(termination=IterationLimit(40))
    assert a.status is b.status is PlanStatus.ITERATION_LIMIT
    assert torch.equal(a.vertices, b.vertices)


def test_an_unfinished_run_may_report_an_approximate_solution():
    cfg = RRTConfig(step_size=0.05, goal_bias=0.0, max_iterations=30)
    res = RRT(_box_problem(), FreeEvaluator(), cfg).solve(approximate=True)
    assert res.status is PlanStatus.APPROXIMATE_SOLUTION
    assert res.stopped_by is PlanStatus.ITERATION_LIMIT
    assert "iteration limit" in res.stop_reason and len(res.path) > 1


class _StateChecked(FreeEvaluator):
    def __init__(self, bad):
        self.bad = torch.tensor(bad, dtype=torch.float64)

    def check_state(self, q):
        return "in collision" if torch.equal(q, self.bad) else "ok"


@pytest.mark.parametrize(
    "bad, status", [((0.0, 0.0), PlanStatus.INVALID_START), ((0.9, 0.9), PlanStatus.INVALID_GOAL)]
)
@pytest.mark.parametrize("cls", [RRT, RRTConnect])
def test_an_invalid_start_or_goal_is_a_status_not_a_search(cls, bad, status):
    res = cls(_box_problem(), _StateChecked(bad), RRTConfig(max_iterations=50)).solve()
    assert res.status is status and res.metrics.iterations == 0
    assert "in collision" in res.stop_reason


def test_extend_reports_trapped_advanced_and_reached():
    space = VectorSpace(np.ones(2), 2)
    wall = RegionEvaluator(lambda x: x[:, 0] > 0.5, n_checks=3)
    counts = Counters()
    ext = Extender(
        space, wall, _box_problem().goal, -np.ones(2), np.ones(2), 0.2, 1e-12, counts, True
    )
    tree = Tree(np.zeros(2), index=space.index())
    assert ext.extend(tree, np.array([0.1, 0.0])).state is Extension.REACHED
    assert ext.extend(tree, np.array([0.1, 0.5])).state is Extension.ADVANCED
    step = ext.extend(tree, np.array([0.9, 0.0]))
    assert step.state is Extension.TRAPPED or tree.vertices[-1][0] <= 0.5
    while step.state is not Extension.TRAPPED:
        step = ext.extend(tree, np.array([0.9, 0.0]))
    assert counts.reasons["obstacle"] == 1 and len(tree) == counts.n_samples


def test_shortcutting_keeps_the_ends_shortens_and_repeats():
    problem = _box_problem(tol=0.1)
    cfg = RRTConfig(step_size=0.1, max_iterations=4000, seed=3, shortcut=50)
    a = RRT(problem, FreeEvaluator(), cfg).solve()
    b = RRT(problem, FreeEvaluator(), cfg).solve()
    plain = RRT(problem, FreeEvaluator(), RRTConfig(step_size=0.1, max_iterations=4000, seed=3))
    ref = plain.solve()
    assert a.success and a.shortcut is not None
    assert torch.equal(a.path, b.path)  # same seed, same shortcut path
    assert torch.equal(a.path[0], ref.path[0]) and torch.equal(a.path[-1], ref.path[-1])
    assert a.shortcut.path_length_before == len(ref.path)
    assert a.shortcut.path_length_after == len(a.path) < len(ref.path)
    assert a.metrics.path_length == len(a.path) and torch.equal(a.vertices, ref.vertices)
    steps = (a.path[1:] - a.path[:-1]).norm(dim=1)
    assert float(steps.max()) <= 0.1 * (1 + 1e-9)  # steps of dx in L1, so no longer in L2


def test_a_shortcut_through_an_obstacle_is_refused():
    problem = PlanningProblem(
        start=torch.tensor([-0.8, 0.0], dtype=torch.float64),
        goal=torch.tensor([0.8, 0.0], dtype=torch.float64),
        lower=-torch.ones(2, dtype=torch.float64),
        upper=torch.ones(2, dtype=torch.float64),
        tolerance=0.05,
    )

    def blocked(x):
        return (x[:, 0].abs() < 0.2) & (x[:, 1] < 0.5)

    ev = RegionEvaluator(blocked, n_checks=5)
    cfg = RRTConfig(step_size=0.05, max_iterations=6000, seed=0, shortcut=100)
    res = RRT(problem, ev, cfg).solve()
    assert res.success and res.shortcut.accepted > 0
    seg = (
        res.path[:-1, None]
        + torch.linspace(0, 1, 5)[None, :, None] * (res.path[1:] - res.path[:-1])[:, None]
    )
    assert not bool(blocked(seg.reshape(-1, 2)).any())
