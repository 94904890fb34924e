"""The compiled single-query path equals the torch path on recorded mRRT planning queries."""

from pathlib import Path

import numpy as np
import pytest
import torch

import torchmanifold
from torchmanifold import Projection, ProjectionConfig, Snake, SnakeConfig, walk
from torchmanifold.compiled import CompiledManifold
from torchmanifold.exceptions import InvalidArgumentError, TorchManifoldError

DATA = Path(__file__).parents[1] / "data"
# ManifoldRRTConfig's defaults: the settings the planner queries were recorded with
PROJ, SNAKE = ProjectionConfig(max_step=0.25), SnakeConfig(rtol=1e-4)
ATOL = 1e-9  # relative to the points' size (kick configurations have norms of 1-2)
# Snakes far from the tree relax for up to 100 iterations, and their interior points amplify
# rounding differences (Householder QR against Gram-Schmidt, BLAS summation order) by about
# 1.15x per iteration in this model's curved regions; the end that becomes the tree's next
# vertex (the walk point, one step from the node) stays within ATOL; lengths and whole
# paths are held to PATH_ATOL.
PATH_ATOL = 1e-7

needs_numba = pytest.mark.skipif(not CompiledManifold.available(), reason="numba not installed")


@pytest.fixture(scope="module")
def kick():
    model = torchmanifold.load(DATA / "mrrt_kick_model.safetensors")
    with np.load(DATA / "mrrt_kick_queries.npz", allow_pickle=False) as f:
        queries = dict(f)
    return model, queries


@pytest.fixture(scope="module")
def compiled(kick):
    return CompiledManifold(kick[0], PROJ, SNAKE)


def _maxdiff(a, b) -> float:
    """Largest difference, relative to the size of b where that exceeds 1."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max()) / max(1.0, float(np.abs(b).max()))


@needs_numba
def test_recorded_projections_agree(kick, compiled):
    model, qs = kick
    proj = Projection(model, PROJ)
    worst, n = 0.0, len(qs["project_x"])
    assert n >= 300
    for x, rec in zip(qs["project_x"], qs["project_point"], strict=True):
        ref = proj(torch.from_numpy(x)[None])
        p, ok, it = compiled.project(x)
        assert ok == bool(ref.converged[0]) and it == int(ref.iterations[0])
        worst = max(worst, _maxdiff(p, ref.points[0]))
        assert _maxdiff(ref.points[0], rec) <= ATOL, "torch path moved since recording"
    assert worst <= ATOL, f"max point difference {worst:.3g}"
    assert bool((~qs["project_converged"]).any()), "the record covers failed projections"


@needs_numba
def test_recorded_nearest_and_walk_agree(kick, compiled):
    """Every recorded GEODESIC_D query picks the same vertex; the STEP point (the tree's next
    vertex) agrees within ATOL on at least 99 % of queries and within 10 ATOL on all."""
    model, qs = kick
    snake = Snake(model, SNAKE, PROJ)
    dx = float(qs["dx"])
    n = len(qs["nearest_query"])
    assert n >= 300
    length, paths, steps = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n):
        q = qs["nearest_query"][k]
        off, m = int(qs["nearest_offset"][k]), int(qs["nearest_m"][k])
        nodes = qs["nodes"][off : off + m]
        ref = snake.nearest(torch.from_numpy(q)[None], torch.from_numpy(nodes))
        i, dist, path = compiled.nearest(q, nodes)
        assert i == int(ref.index[0]) == int(qs["nearest_index"][k]), f"query {k}: vertex differs"
        length[k] = abs(dist - float(ref.distance[0]))
        paths[k] = _maxdiff(path, ref.paths[0])
        step = compiled.walk(path, dx)
        steps[k] = _maxdiff(step, walk(ref.paths, dx).points[0])
        assert _maxdiff(step, qs["walk_point"][k]) <= 10 * ATOL, f"query {k}: step vs record"
    msg = (
        f"max differences: length {length.max():.3g}, path {paths.max():.3g}, "
        f"step {steps.max():.3g}; steps over {ATOL:g}: {int((steps > ATOL).sum())}/{n}"
    )
    assert float((steps <= ATOL).mean()) >= 0.99 and steps.max() <= 10 * ATOL, msg
    assert length.max() <= PATH_ATOL and paths.max() <= PATH_ATOL, msg


@needs_numba
def test_goal_snakes_agree(kick, compiled):
    """The goal test's snake: recorded steps to the last tree vertices."""
    model, qs = kick
    snake = Snake(model, SNAKE, PROJ)
    a, b = qs["nodes"][:-20], qs["nodes"][20:]
    ref = snake(torch.from_numpy(a), torch.from_numpy(b))
    for k in range(0, len(a), 15):
        path, length = compiled.snake(a[k], b[k])
        assert abs(length - float(ref.lengths[k])) <= ATOL
        assert _maxdiff(path, ref.paths[k]) <= PATH_ATOL


@needs_numba
def test_compiled_edge_cases(kick, compiled):
    model, qs = kick
    a = qs["nodes"][3]
    path, length = compiled.snake(a, a)  # zero-length snake
    assert length <= 1e-12 and np.isfinite(path).all()
    assert np.array_equal(compiled.walk(a[None], 0.1), a)  # one-point path: its point
    ref = walk(torch.from_numpy(qs["nodes"][:5])[None], 1e3)  # dx longer than the path
    assert np.array_equal(compiled.walk(qs["nodes"][:5], 1e3), ref.points[0].numpy())
    with pytest.raises(InvalidArgumentError, match="shape"):
        compiled.project(a[:5])
    with pytest.raises(InvalidArgumentError, match="dx"):
        compiled.walk(qs["nodes"][:5], 0.0)
    with pytest.raises(InvalidArgumentError, match="float64"):
        CompiledManifold(torchmanifold.load(DATA / "mrrt_kick_model.safetensors").float())


def test_unavailable_without_numba(kick, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "numba" else real(name, *a)
    )
    assert not CompiledManifold.available()
    with pytest.raises(TorchManifoldError, match="numba"):
        CompiledManifold(kick[0], PROJ, SNAKE)


@needs_numba
def test_kernels_are_cached_on_disk_and_strict():
    """Every compiled kernel caches its machine code on disk and runs without fastmath."""
    from numba.core.registry import CPUDispatcher

    from torchmanifold.compiled import _numba

    kernels = [f for f in vars(_numba).values() if isinstance(f, CPUDispatcher)]
    assert len(kernels) >= 8
    for f in kernels:
        assert type(f._cache).__name__ != "NullCache", f"{f.__name__} is not cached"
        assert not f.targetoptions.get("fastmath"), f"{f.__name__} uses fastmath"
