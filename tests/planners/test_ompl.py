"""OMPL's planners on our problems (the [ompl] extra): our evaluator judges every motion in
the direction of motion, our goal and seed, cRRT's metrics. Tiny 2-D problems, each run well
under a second."""

import math

import numpy as np
import pytest
import torch

pytest.importorskip("ompl", reason="the optional extra [ompl] is not installed")

from planners import (  # noqa: E402
    ConfigurationGoal,
    EvaluationResult,
    Goal,
    InvalidConfigError,
    InvalidProblemError,
    PlanningProblem,
    PlanStatus,
    RegionEvaluator,
)
from planners.ompl import (  # noqa: E402
    PLANNERS,
    AnalyticConstraint,
    OMPLConfig,
    OMPLPlanner,
    OMPLUnavailableError,
    make_planner,
)

FLAT = [k for k, s in PLANNERS.items() if not s.projected and k != "ompl-bitrrt"]


def wall(x: torch.Tensor) -> torch.Tensor:
    """A wall |x0| < 0.1 from below up to x1 = 0.6 (the way round is above it)."""
    return (x[:, 0].abs() < 0.1) & (x[:, 1] < 0.6)


class Recording:
    """Wraps an evaluator and keeps every judged edge (q_from, q_to, valid)."""

    def __init__(self, inner):
        self.inner, self.edges = inner, []

    def evaluate(self, q_from, q_to):
        res = self.inner.evaluate(q_from, q_to)
        for a, b, v in zip(q_from, q_to, res.valid, strict=True):
            self.edges.append((a.numpy().tobytes() + b.numpy().tobytes(), bool(v)))
        return res


def problem(goal=None, tol=0.05):
    return PlanningProblem(
        torch.tensor([-0.5, 0.0]),
        torch.tensor([0.5, 0.0]) if goal is None else goal,
        -torch.ones(2),
        torch.ones(2),
        tolerance=None if isinstance(goal, Goal) else tol,
    )


def solve(name, ev, prob=None, **cfg):
    cfg = {"step_size": 0.1, "seed": 3, "max_iterations": 3000, **cfg}
    return make_planner(name, prob or problem(), ev, OMPLConfig(**cfg)).solve()


@pytest.mark.parametrize("name", FLAT)
def test_every_path_edge_was_judged_valid_in_the_direction_of_motion(name):
    ev = Recording(RegionEvaluator(wall))
    r = solve(name, ev)
    assert r.status is PlanStatus.SUCCESS and r.end == "connected"
    p = r.path.numpy()
    assert np.array_equal(p[0], [-0.5, 0.0]) and np.array_equal(p[-1], [0.5, 0.0])
    valid = {k for k, v in ev.edges if v}
    assert all(a.tobytes() + b.tobytes() in valid for a, b in zip(p[:-1], p[1:], strict=True))
    assert not wall(r.path).any()


@pytest.mark.parametrize("name", FLAT)
def test_the_metrics_count_what_the_evaluator_saw(name):
    ev = Recording(RegionEvaluator(wall))
    r = solve(name, ev)
    m = r.metrics
    assert m.n_samples == len(ev.edges)
    assert m.n_invalid == sum(not v for _, v in ev.edges) == sum(r.invalid_reasons.values())
    assert m.path_length == len(r.path) and m.tree_size == len(r.vertices) == len(r.parents)
    assert m.iterations >= 1 and m.wall_time_s >= m.evaluator_time_s > 0
    assert math.isfinite(m.smoothness)


class OneWay:
    """Valid only for motions that do not decrease x0: judging an edge backwards fails."""

    def evaluate(self, q_from, q_to):
        ok = q_to[:, 0] >= q_from[:, 0]
        return EvaluationResult(ok, ["ok" if v else "backwards" for v in ok.tolist()])


@pytest.mark.parametrize("name", [k for k in FLAT if PLANNERS[k].directional])
def test_a_directional_evaluator_is_asked_in_the_direction_of_motion(name):
    r = solve(name, OneWay())
    assert r.status is PlanStatus.SUCCESS
    assert (np.diff(r.path.numpy()[:, 0]) >= 0).all()


def test_a_planner_that_judges_goal_tree_edges_backwards_never_returns_them_as_success():
    """BKPIECE1 judges its goal tree away from the goal: the path is judged again forward."""
    r = solve("ompl-bkpiece1", OneWay())
    assert r.status is not PlanStatus.SUCCESS
    assert r.end == "judged invalid in the direction of motion"
    assert r.invalid_reasons["backwards"] >= 1


@pytest.mark.parametrize("name", ["ompl-rrt", "ompl-rrtconnect", "ompl-kpiece1"])
def test_the_same_seed_gives_the_same_run_and_another_seed_another(name):
    a, b = solve(name, RegionEvaluator(wall)), solve(name, RegionEvaluator(wall))
    assert torch.equal(a.path, b.path) and torch.equal(a.vertices, b.vertices)
    assert torch.equal(a.parents, b.parents) and a.invalid_reasons == b.invalid_reasons
    fields = ("n_samples", "n_invalid", "iterations", "tree_size", "n_connections")
    assert all(getattr(a.metrics, f) == getattr(b.metrics, f) for f in fields)
    c = solve(name, RegionEvaluator(wall), seed=4)
    assert not torch.equal(a.vertices, c.vertices)


def test_bitrrt_runs_where_ompl_binds_it_and_is_a_clear_error_where_not():
    import ompl.geometric as og

    if hasattr(og, "BiTRRT"):
        assert solve("ompl-bitrrt", RegionEvaluator(wall)).status is PlanStatus.SUCCESS
    else:
        with pytest.raises(OMPLUnavailableError, match="ompl.geometric.BiTRRT"):
            solve("ompl-bitrrt", RegionEvaluator(wall))


def closed(x):
    """The goal (0.5, 0) enclosed by a ring: unreachable."""
    r = (x - torch.tensor([0.5, 0.0])).norm(dim=1)
    return (r > 0.15) & (r < 0.3)


def test_an_iteration_budget_ends_the_run_after_that_many_iterations():
    r = solve("ompl-rrt", RegionEvaluator(closed), max_iterations=40)
    assert r.status is PlanStatus.ITERATION_LIMIT and r.metrics.iterations == 40
    assert r.end == "not reached" and r.goal_distance > 0.05


def test_a_sample_budget_ends_the_run_at_the_first_iteration_past_it():
    r = solve("ompl-rrt", RegionEvaluator(closed), max_samples=25)
    assert r.status is PlanStatus.SAMPLE_LIMIT
    assert r.metrics.n_samples == 25  # RRT judges one motion per iteration (no goal met)


class Lengths:
    """Records the weighted length of every edge it is asked about."""

    def __init__(self, inner, w):
        self.inner, self.w, self.lengths = inner, w, []

    def evaluate(self, q_from, q_to):
        self.lengths += (((q_to - q_from).numpy() * self.w) ** 2).sum(1).tolist()
        return self.inner.evaluate(q_from, q_to)


@pytest.mark.parametrize("name", FLAT)
def test_no_judged_edge_and_no_path_step_is_longer_than_the_step_size(name):
    """In the weighted metric; KPIECE1's goal samples and near-sample box are split."""
    w = np.array([3.0, 1.0])
    ev = Lengths(RegionEvaluator(wall), w)
    r = solve(name, ev, weights=(3.0, 1.0), max_iterations=1000)
    assert r.success or name == "ompl-bkpiece1"  # BKPIECE1 needs more here; its edges count
    assert max(ev.lengths) <= (0.1 * (1 + 1e-12)) ** 2
    steps = np.sqrt(((np.diff(r.path.numpy(), axis=0) * w) ** 2).sum(1))
    assert (steps <= 0.1 * (1 + 1e-12)).all()


def test_a_refused_arrival_is_no_success():
    goal = ConfigurationGoal(torch.tensor([0.5, 0.0]), 0.05, arrival=lambda ev: "wrong phase")
    r = solve("ompl-rrt", RegionEvaluator(wall), prob=problem(goal), max_iterations=300)
    assert r.status is PlanStatus.ITERATION_LIMIT
    assert r.invalid_reasons["goal arrival: wrong phase"] >= 1
    assert r.metrics.n_connection_failures >= 1


def test_a_start_in_the_goal_is_a_path_to_the_goal_configuration():
    prob = PlanningProblem(
        torch.tensor([0.48, 0.0]), torch.tensor([0.5, 0.0]), -torch.ones(2), torch.ones(2),
        tolerance=0.05,
    )  # fmt: skip
    r = solve("ompl-rrtconnect", RegionEvaluator(wall), prob=prob)
    assert r.success and r.path.tolist() == [[0.48, 0.0], [0.5, 0.0]]
    assert r.metrics.n_samples == 1


class Raising:
    def evaluate(self, q_from, q_to):
        raise RuntimeError("simulator crashed")


def test_an_evaluator_that_raises_makes_invalid_motions_not_a_crash():
    r = solve("ompl-rrt", Raising(), max_iterations=20)
    assert not r.success and r.metrics.n_invalid == r.metrics.n_samples == 20
    assert r.invalid_reasons == {"evaluator raised RuntimeError: simulator crashed": 20}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"step_size": 0}, "step_size"),
        ({"goal_bias": 1.5}, "goal_bias"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"seed": -1}, "seed"),
        ({"lambda_": 1.0}, "lambda_"),
        ({"weights": (1.0, float("nan"))}, r"weights\[1\]"),
    ],
)
def test_bad_settings_are_named(kwargs, match):
    with pytest.raises(InvalidConfigError, match=match):
        OMPLConfig(**kwargs)


def test_bad_planner_names_and_weights_are_named_before_any_work():
    with pytest.raises(InvalidConfigError, match="unknown OMPL planner 'ompl-rtt'"):
        make_planner("ompl-rtt", problem(), RegionEvaluator(wall))
    with pytest.raises(InvalidConfigError, match="weights must have D=2"):
        make_planner("ompl-rrt", problem(), RegionEvaluator(wall), OMPLConfig(weights=(1.0,)))
    with pytest.raises(InvalidConfigError, match="plans on a constraint"):
        make_planner("ompl-projected-rrt", problem(), RegionEvaluator(wall))


# ----------------------------------------------------------------- projected (true constraint)


def sphere_constraint(tol=1e-9):
    return AnalyticConstraint(
        lambda q: np.array([np.linalg.norm(q) - 1.0]),
        3,
        1,
        lambda q: (q / np.linalg.norm(q))[None],
        tolerance=tol,
        name="unit sphere",
    )


def band(x):
    """A band around the equator, open only at x0 > 0.3."""
    return (x[:, 2].abs() < 0.1) & (x[:, 0] < 0.3)


def pole_problem():
    return PlanningProblem(
        torch.tensor([0.0, 0.0, -1.0]), torch.tensor([0.0, 0.0, 1.0]),
        torch.full((3,), -1.5), torch.full((3,), 1.5), tolerance=0.05,
    )  # fmt: skip


@pytest.mark.parametrize("name", ["ompl-projected-rrt", "ompl-projected-rrtconnect"])
def test_projected_paths_keep_to_the_true_constraint_between_their_vertices(name):
    ev = Recording(RegionEvaluator(band))
    cfg = OMPLConfig(step_size=0.3, seed=1, max_iterations=2000)
    r = make_planner(name, pole_problem(), ev, cfg, constraint=sphere_constraint()).solve()
    assert r.success
    p = r.path.numpy()
    assert np.abs(np.linalg.norm(p, axis=1) - 1).max() <= 1e-9
    # each straight edge is one judged step of at most lambda * delta: its midpoint lies
    # within 1 - sqrt(1 - (L/2)^2) of the unit sphere
    L = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert L.max() <= cfg.lambda_ * cfg.geodesic_step
    mid = np.linalg.norm((p[1:] + p[:-1]) / 2, axis=1)
    assert ((1 - mid) <= 1 - np.sqrt(1 - (L / 2) ** 2) + 1e-9).all()
    valid = {k for k, v in ev.edges if v}
    assert all(a.tobytes() + b.tobytes() in valid for a, b in zip(p[:-1], p[1:], strict=True))
    assert not band(r.path).any()


def test_a_start_off_the_constraint_is_named():
    prob = PlanningProblem(
        torch.tensor([0.0, 0.0, -0.9]), torch.tensor([0.0, 0.0, 1.0]),
        torch.full((3,), -1.5), torch.full((3,), 1.5), tolerance=0.05,
    )  # fmt: skip
    with pytest.raises(InvalidProblemError, match=r"the start is off the constraint 'unit sphere'"):
        make_planner("ompl-projected-rrt", prob, RegionEvaluator(band),
                     constraint=sphere_constraint())  # fmt: skip


def test_a_constraint_on_other_coordinates_is_named():
    with pytest.raises(InvalidConfigError, match="D=3 coordinates; the problem has 2"):
        make_planner("ompl-projected-rrt", problem(), RegionEvaluator(wall),
                     constraint=sphere_constraint())  # fmt: skip


def test_the_experiments_registry_runs_an_ompl_planner_with_the_trial_settings():
    from types import SimpleNamespace

    from robots.experiments import PLANNERS

    settings = SimpleNamespace(step_scale=1.0, goal_bias=0.1, max_iterations=3000,
                               max_time_s=None)  # fmt: skip
    run = PLANNERS["OMPL-RRTConnect"]
    r = run(problem(), RegionEvaluator(wall), SimpleNamespace(step_size=0.1), settings, 3, {})
    assert r.success and r.planner == "OMPL-RRTConnect"
    assert {"OMPL-RRT", "OMPL-KPIECE1", "OMPL-BiTRRT"} <= set(PLANNERS)


class RightEdge(Goal):
    """A goal region without a configuration: x0 >= 0.8 (distance 0.8 - x0 outside)."""

    def distance(self, q, space):
        return max(0.0, 0.8 - float(q[0]))

    def sample(self, rng):
        u = rng.uniform(2)
        return np.array([0.8 + 0.2 * u[0], -1.0 + 2.0 * u[1]])


@pytest.mark.parametrize("name", ["ompl-rrt", "ompl-rrtconnect"])
def test_a_goal_region_without_a_configuration_is_reached_within_tolerance(name):
    r = solve(name, RegionEvaluator(wall), prob=problem(RightEdge(0.01)))
    assert r.success and r.end == "within tolerance"
    assert r.path[-1, 0] >= 0.8 - 0.01


def test_another_single_threaded_ompl_planner_runs_by_its_class_name():
    ev = OneWay()
    r = OMPLPlanner(problem(), ev, OMPLConfig(step_size=0.1, seed=1), planner="LBKPIECE1").solve()
    assert r.planner == "OMPL-LBKPIECE1"
    assert not r.success or (np.diff(r.path.numpy()[:, 0]) >= 0).all()  # judged forward


def test_a_multithreaded_ompl_planner_is_refused_not_hung():
    with pytest.raises(InvalidConfigError, match="PRM grows its roadmap in a second thread"):
        OMPLPlanner(problem(), RegionEvaluator(wall), planner="PRM")
