"""The goal, space and random-stream contracts: shortcuts, goal regions, backends, replay."""

import copy
import sys
import types
import warnings

import numpy as np
import pytest
import torch

from planners import (
    RRT,
    CompiledLSMLSpace,
    ConfigurationGoal,
    FreeEvaluator,
    Goal,
    InvalidConfigError,
    InvalidProblemError,
    ManifoldRRT,
    ManifoldRRTConfig,
    PlanningProblem,
    PlanStatus,
    RandomStream,
    RecordedStream,
    RRTConfig,
    TorchLSMLSpace,
    VectorSpace,
)
from torchmanifold import Projection, Snake, walk


def line_problem(goal=None, tol=0.05):
    g = torch.tensor([1.0]) if goal is None else goal
    return PlanningProblem(
        torch.tensor([0.0]), g, torch.tensor([-1.0]), torch.tensor([2.0]), None if goal else tol
    )


def same_tree(a, b):
    return (
        torch.equal(a.vertices, b.vertices)
        and torch.equal(a.parents, b.parents)
        and torch.equal(a.path, b.path)
        and a.metrics.iterations == b.metrics.iterations
    )


# goals ------------------------------------------------------------------------------------


def test_tensor_goal_is_the_configuration_goal_shortcut(problem, cap_evaluator):
    explicit = PlanningProblem(
        problem.start,
        ConfigurationGoal(problem.goal.configuration(), problem.tolerance),
        problem.lower,
        problem.upper,
    )
    assert isinstance(problem.goal, ConfigurationGoal)
    assert explicit.tolerance == problem.tolerance
    cfg = RRTConfig(step_size=0.3, max_iterations=3000, seed=1)
    a = RRT(problem, cap_evaluator(), cfg).solve()
    b = RRT(explicit, cap_evaluator(), cfg).solve()
    assert a.success and same_tree(a, b)


def test_goal_tolerance_given_twice_must_agree():
    with pytest.raises(InvalidProblemError, match="differs from the goal's"):
        PlanningProblem(
            torch.zeros(1), ConfigurationGoal([1.0], 0.1), -torch.ones(1), 2 * torch.ones(1), 0.2
        )
    with pytest.raises(InvalidProblemError, match="needs a tolerance"):
        PlanningProblem(torch.zeros(1), torch.ones(1), -torch.ones(1), 2 * torch.ones(1))


def test_goal_tolerance_is_the_planners_space_distance():
    """The same goal, judged in each planner's metric: L1 and L2 disagree at (0.6, 0.6)."""
    goal = ConfigurationGoal([1.0, 1.0], 0.6)
    q = np.array([0.6, 0.6])
    assert not goal.is_satisfied(q, VectorSpace(np.ones(2), norm=1))  # 0.8
    assert goal.is_satisfied(q, VectorSpace(np.ones(2), norm=2))  # 0.566


class Interval(Goal):
    """Reach x0 in [lo, hi] (a goal region that is not one configuration)."""

    def __init__(self, lo, hi):
        super().__init__(tolerance=1e-12)
        self.lo, self.hi = lo, hi
        self.samples = 0

    def distance(self, q, space):
        return float(max(self.lo - q[0], q[0] - self.hi, 0.0))

    def sample(self, rng):
        self.samples += 1
        return np.array([self.lo + (self.hi - self.lo) * rng.random()])


def test_goal_region_is_sampled_and_reached():
    goal = Interval(1.5, 1.9)
    res = RRT(line_problem(goal), FreeEvaluator(), RRTConfig(step_size=0.3, goal_bias=1.0)).solve()
    assert res.success and goal.samples == res.metrics.iterations
    assert 1.5 <= float(res.path[-1, 0]) <= 1.9
    assert res.goal_distance == 0.0


def test_accept_hook_is_part_of_the_goal():
    """The goal at 1.0 is always refused: the run cannot succeed, and once the goal is a tree
    vertex every goal-biased step from it is degenerate."""
    seen = []

    def accept(q):
        seen.append(q)
        q[0] = 99.0  # a hostile hook cannot move the vertex
        return False

    p = line_problem(ConfigurationGoal([1.0], 0.05, accept=accept))
    res = RRT(p, FreeEvaluator(), RRTConfig(step_size=0.3, goal_bias=1.0, max_iterations=8)).solve()
    assert res.status is PlanStatus.ITERATION_LIMIT and seen
    assert float(res.vertices.max()) == pytest.approx(1.0)
    assert res.metrics.n_degenerate == 8 - 4


# spaces -----------------------------------------------------------------------------------


@pytest.mark.parametrize("norm", [1, 2])
def test_vector_space_nearest_is_the_torch_argmin(norm):
    g = torch.Generator().manual_seed(0)
    w = torch.rand(10, generator=g, dtype=torch.float64) + 0.5
    space = VectorSpace(w.numpy(), norm)
    buf = np.empty((600, 10))
    pts = torch.rand(600, 10, generator=g, dtype=torch.float64)
    pts[300:310] = pts[5]  # exact ties: the first index wins, as torch's argmin
    buf[:] = pts.numpy()
    for n in (1, 7, 299, 320, 600):  # a growing prefix of one buffer, as in the planner
        for _ in range(20):
            q = torch.rand(10, generator=g, dtype=torch.float64)
            ref = space.distances_torch(pts[:n], q)
            near = space.nearest(q.numpy(), buf[:n])
            assert near.index == int(ref.argmin()) and near.distance == float(ref.min())
        if n > 5:
            near = space.nearest(pts[5].numpy(), buf[:n])
            assert (near.index, near.distance) == (5, 0.0)


def test_crrt_uses_an_injected_space(problem):
    class Counting(VectorSpace):
        calls = 0

        def nearest(self, query, nodes):
            Counting.calls += 1
            return super().nearest(query, nodes)

    planner = RRT(problem, FreeEvaluator(), RRTConfig(step_size=0.3, max_iterations=20))
    planner.space = Counting(np.ones(10), 1)
    planner.solve()
    assert Counting.calls == 20


# random streams ---------------------------------------------------------------------------


def test_stream_equals_single_draws_of_the_generator():
    s = RandomStream(7)
    g = torch.Generator().manual_seed(7)
    for k in (1, 10, 1, 5000, 3):
        want = torch.rand(k, generator=g, dtype=torch.float64).numpy()
        got = np.array([s.random()]) if k == 1 else s.uniform(k)
        np.testing.assert_array_equal(got, want)


def test_seed_range():
    with pytest.raises(InvalidConfigError, match=r"seed must be an integer in \[0, 2\*\*63\)"):
        RRTConfig(seed=2**64)
    with pytest.raises(InvalidConfigError, match=r"seed must be an integer in \[0, 2\*\*63\)"):
        RandomStream(2**63)
    RRTConfig(seed=2**63 - 1)
    RandomStream(2**63 - 1).random()


def test_crrt_replays_a_recorded_stream(problem, cap_evaluator):
    cfg = RRTConfig(step_size=0.3, max_iterations=400, seed=3)
    rec = RandomStream(3, record=True)
    a = RRT(problem, cap_evaluator(), cfg, stream=rec).solve()
    b = RRT(
        problem,
        cap_evaluator(),
        RRTConfig(step_size=0.3, max_iterations=400, seed=99),
        stream=RecordedStream(rec.drawn),
    ).solve()
    c = RRT(problem, cap_evaluator(), cfg).solve()
    assert same_tree(a, b) and same_tree(a, c)


def test_exhausted_replay_raises(problem):
    planner = RRT(
        problem, FreeEvaluator(), RRTConfig(max_iterations=10), stream=RecordedStream([0.5] * 3)
    )
    with pytest.raises(IndexError, match="exhausted"):
        planner.solve()


# the compiled backend, through a fake that wraps the torch objects -------------------------


class FakeCompiledManifold:
    """The contract of torchmanifold.compiled.CompiledManifold, computed by the torch objects."""

    instances = 0

    def __init__(self, model, projection, snake):
        FakeCompiledManifold.instances += 1
        self.proj = Projection(model, projection)
        self.snk = Snake(model, snake, projection)
        self.calls = {"project": 0, "snake": 0, "nearest": 0, "walk": 0}

    @staticmethod
    def available():
        return True

    def project(self, x):
        self.calls["project"] += 1
        r = self.proj(torch.from_numpy(x)[None])
        return r.points[0].numpy(), bool(r.converged[0]), int(r.iterations[0])

    def snake(self, a, b):
        self.calls["snake"] += 1
        r = self.snk(torch.from_numpy(a)[None], torch.from_numpy(b)[None])
        return r.paths[0].numpy(), float(r.lengths[0])

    def nearest(self, query, nodes):
        self.calls["nearest"] += 1
        r = self.snk.nearest(torch.from_numpy(query)[None], torch.from_numpy(nodes))
        return int(r.index[0]), float(r.distance[0]), r.paths[0].numpy()

    def walk(self, path, dx):
        self.calls["walk"] += 1
        return walk(torch.from_numpy(path)[None], dx).points[0].numpy()


@pytest.fixture
def fake_compiled(monkeypatch):
    mod = types.ModuleType("torchmanifold.compiled")
    mod.CompiledManifold = FakeCompiledManifold
    monkeypatch.setitem(sys.modules, "torchmanifold.compiled", mod)
    return mod


@pytest.mark.parametrize("backend", ["compiled", "auto"])
def test_compiled_backend_builds_the_torch_tree(
    problem, model, cap_evaluator, fake_compiled, backend
):
    cfg = ManifoldRRTConfig(step_size=0.1, max_iterations=40, seed=1)
    rec = RandomStream(1, record=True)
    ref = ManifoldRRT(problem, cap_evaluator(), model, cfg, stream=rec).solve()
    planner = ManifoldRRT(
        problem,
        cap_evaluator(),
        model,
        ManifoldRRTConfig(step_size=0.1, max_iterations=40, seed=1, backend=backend),
        stream=RecordedStream(rec.drawn),
    )
    assert isinstance(planner.space, CompiledLSMLSpace)
    res = planner.solve()
    assert torch.equal(ref.vertices, res.vertices) and torch.equal(ref.parents, res.parents)
    calls = planner.space._cm.calls
    assert calls["project"] >= res.metrics.iterations and calls["nearest"] > 0
    assert calls["walk"] == calls["nearest"]


def test_auto_falls_back_to_torch(problem, model, monkeypatch, fake_compiled):
    monkeypatch.setattr(FakeCompiledManifold, "available", staticmethod(lambda: False))
    cfg = ManifoldRRTConfig(max_iterations=2, backend="auto")
    assert isinstance(ManifoldRRT(problem, FreeEvaluator(), model, cfg).space, TorchLSMLSpace)
    with pytest.raises(InvalidConfigError, match="backend 'compiled' needs"):
        ManifoldRRT(problem, FreeEvaluator(), model, ManifoldRRTConfig(backend="compiled"))


def test_compiled_needs_a_cpu_float64_model(problem, model, fake_compiled):
    m32 = copy.deepcopy(model).float()
    with pytest.raises(InvalidConfigError, match="needs a model on the CPU in float64"):
        ManifoldRRT(problem, FreeEvaluator(), m32, ManifoldRRTConfig(backend="compiled"))
    cfg = ManifoldRRTConfig(backend="auto", manifold_tolerance=0.05)
    assert isinstance(ManifoldRRT(problem, FreeEvaluator(), m32, cfg).space, TorchLSMLSpace)


def test_auto_without_a_compiled_module_is_torch(problem, model, monkeypatch):
    monkeypatch.setitem(sys.modules, "torchmanifold.compiled", None)  # import fails
    cfg = ManifoldRRTConfig(max_iterations=2, backend="auto")
    assert isinstance(ManifoldRRT(problem, FreeEvaluator(), model, cfg).space, TorchLSMLSpace)


def test_default_backend_is_auto(problem, model, fake_compiled):
    assert ManifoldRRTConfig().backend == "auto"
    assert isinstance(ManifoldRRT(problem, FreeEvaluator(), model).space, CompiledLSMLSpace)


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (dict(backend="numba"), r"backend must be one of \('torch', 'compiled', 'auto'\)"),
        (dict(sampling="grid"), r"sampling must be one of \('box', 'manifold'\)"),
        (dict(sampling_noise=0.0), r"sampling_noise must be a finite number > 0"),
    ],
)
def test_bad_manifold_config(kw, pattern):
    with pytest.raises(InvalidConfigError, match=pattern):
        ManifoldRRTConfig(**kw)


# on-manifold sampling (opt-in) ------------------------------------------------------------


def test_manifold_sampling_reaches_goal_with_few_projection_failures(
    problem, model, cap_evaluator, sphere
):
    box = ManifoldRRT(
        problem,
        cap_evaluator(),
        model,
        ManifoldRRTConfig(step_size=0.1, max_iterations=300, seed=2, goal_bias=0.0),
    )
    on = ManifoldRRT(
        problem,
        cap_evaluator(),
        model,
        ManifoldRRTConfig(step_size=0.1, max_iterations=300, seed=2, sampling="manifold"),
    )
    # the random points themselves: near the sphere, unlike box samples
    pts = np.stack([on._random_point() for _ in range(50)])
    box_pts = np.stack([box._random_point() for _ in range(50)])
    d_on = sphere.distance(torch.from_numpy(pts))
    d_box = sphere.distance(torch.from_numpy(box_pts))
    assert float(d_on.median()) < 0.1 * float(d_box.median()), (d_on.median(), d_box.median())
    on.clear()
    res = on.solve()
    assert res.success, res.metrics
    assert res.metrics.n_projection_failures <= 2
    assert float(sphere.distance(res.path).max()) < 0.01


def test_vector_space_nearest_survives_overflowing_screens():
    """The overflowing screen falls back to torch, and warns nothing."""
    space = VectorSpace(np.ones(2), 2)
    nodes = np.array([[1e200, 0.0], [0.0, 0.0], [3e200, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        near = space.nearest(np.array([2e200, 0.0]), nodes)
    ref = space.distances_torch(torch.from_numpy(nodes), torch.tensor([2e200, 0.0]))
    assert near.index == int(ref.argmin())
