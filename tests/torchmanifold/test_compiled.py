"""The compiled single-query path equals the torch path on recorded mRRT planning queries.

The recording holds the numerics it was made in (``numerics``: mode, CPU, torch capability).
Pinned then and now (:mod:`torchmanifold.numerics`), the torch path reproduces it bit for bit on
any x86-64 CPU. Otherwise (``MRRT_NUMERICS=native``, another code path) the torch path's answers
are held to the recording by the same criterion as the compiled path is held to torch: ATOL, or
NOISE times torch's own one-ulp spread on at most 1 % of the queries (the ill-conditioned ones).
"""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

import torchmanifold
from torchmanifold import Projection, ProjectionConfig, Snake, SnakeConfig, numerics, walk
from torchmanifold.compiled import CompiledManifold
from torchmanifold.exceptions import InvalidArgumentError, TorchManifoldError

DATA = Path(__file__).parents[1] / "data"
# ManifoldRRTConfig's defaults: the settings the planner queries were recorded with
PROJ, SNAKE = ProjectionConfig(max_step=0.25), SnakeConfig(rtol=1e-4)
ATOL = 1e-9  # relative to the points' size (kick configurations have norms of 1-2)
# A few recorded queries are ill-conditioned: a chord point's projection bounces through some
# 30 step halvings before it converges, and that amplifies the reference's own rounding noise
# (the RBF features' ~1e-14) to 1e-8. There the torch path disagrees with itself by as much
# when the query moves by one ulp, so no float64 implementation that is not bit-identical
# can agree with it to ATOL. Such queries are held to NOISE times that own spread, and may be
# at most 1 % of the record.
NOISE = 4.0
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


def _bit_exact(qs) -> bool:
    """Were the recording and this process both made in the pinned numerics?"""
    made = json.loads(str(qs["numerics"]))
    return made["mode"] == "pinned" and numerics.describe()["mode"] == "pinned"


def test_the_recording_says_how_it_was_made(kick):
    made = json.loads(str(kick[1]["numerics"]))
    assert made["mode"] in numerics.MODES and made["cpu"] and made["torch_capability"]
    if made["mode"] == "pinned":
        assert made["torch_capability"] == "DEFAULT"  # ATEN_CPU_CAPABILITY=default


def _maxdiff(a, b) -> float:
    """Largest difference, relative to the size of b where that exceeds 1."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max()) / max(1.0, float(np.abs(b).max()))


@needs_numba
def test_recorded_projections_agree(kick, compiled):
    model, qs = kick
    proj = Projection(model, PROJ)
    exact = _bit_exact(qs)
    worst, n, ill = 0.0, len(qs["project_x"]), []
    assert n >= 300
    for k, (x, rec) in enumerate(zip(qs["project_x"], qs["project_point"], strict=True)):
        ref = proj(torch.from_numpy(x)[None])
        p, ok, it = compiled.project(x)
        assert ok == bool(ref.converged[0]) and it == int(ref.iterations[0])
        worst = max(worst, _maxdiff(p, ref.points[0]))
        if exact:
            assert np.array_equal(ref.points[0].numpy(), rec), f"query {k}: torch path moved"
        elif (diff := _maxdiff(ref.points[0], rec)) > ATOL:
            spread = _own_spread(lambda y: proj(torch.from_numpy(y)[None]).points[0].numpy(), x)
            ill.append(f"query {k}: {diff:.3g} from the recording (own spread {spread:.3g})")
            assert diff <= NOISE * spread, ill[-1]
    assert len(ill) <= 0.01 * n, f"{len(ill)}/{n} over {ATOL:g}: {ill}"
    assert worst <= ATOL, f"max point difference {worst:.3g}"
    assert bool((~qs["project_converged"]).any()), "the record covers failed projections"


def _own_spread(reference, x: np.ndarray) -> float:
    """Rounding noise of the torch reference at one query: the largest change of its answer
    (a flat array) when x (D,) moves by one or two ulps, up or down."""
    base = reference(x)
    moved = []
    for direction in (np.inf, -np.inf):
        y = x
        for _ in range(2):
            y = np.nextafter(y, direction)
            moved.append(_maxdiff(reference(y), base))
    return max(moved)


@needs_numba
def test_recorded_nearest_and_walk_agree(kick, compiled):
    """Every recorded GEODESIC_D query picks the same vertex, and the winning path, its
    length and the STEP point (the tree's next vertex) agree within ATOL, or within NOISE
    times the reference's own one-ulp spread on the rare queries where that exceeds ATOL."""
    model, qs = kick
    snake = Snake(model, SNAKE, PROJ)
    dx = float(qs["dx"])
    exact, dim = _bit_exact(qs), qs["nodes"].shape[1]
    n = len(qs["nearest_query"])
    assert n >= 300
    ill = []
    for k in range(n):
        q = qs["nearest_query"][k]
        off, m = int(qs["nearest_offset"][k]), int(qs["nearest_m"][k])
        nodes = torch.from_numpy(qs["nodes"][off : off + m])

        def reference(x, nodes=nodes):
            ref = snake.nearest(torch.from_numpy(x)[None], nodes)
            step = walk(ref.paths, dx).points[0]
            return np.concatenate([step, ref.paths[0].ravel(), ref.distance]), int(ref.index[0])

        ref, index = reference(q)
        i, dist, path = compiled.nearest(q, nodes.numpy())
        assert i == index == int(qs["nearest_index"][k]), f"query {k}: vertex differs"
        if exact:
            assert np.array_equal(ref[:dim], qs["walk_point"][k]), f"query {k}: torch moved"
        step = compiled.walk(path, dx)
        diff = max(
            _maxdiff(np.concatenate([step, path.ravel(), [dist]]), ref),
            _maxdiff(step, qs["walk_point"][k]),  # the recorded next vertex
        )
        if diff > ATOL:
            spread = _own_spread(lambda x: reference(x)[0], q)
            ill.append(f"query {k}: {diff:.3g} (torch's own spread {spread:.3g})")
            assert diff <= NOISE * spread, ill[-1]
    assert len(ill) <= 0.01 * n, f"{len(ill)}/{n} queries over {ATOL:g}: {ill}"


@needs_numba
def test_goal_snakes_agree(kick, compiled):
    """The goal test's snake between recorded tree vertices: within ATOL, or (at most one of
    them, or 1 %) within NOISE times torch's own one-ulp spread."""
    model, qs = kick
    snake = Snake(model, SNAKE, PROJ)
    a, b = qs["nodes"][:-20], qs["nodes"][20:]
    ref = snake(torch.from_numpy(a), torch.from_numpy(b))
    ks, ill = range(0, len(a), 15), []
    for k in ks:
        path, length = compiled.snake(a[k], b[k])
        diff = max(abs(length - float(ref.lengths[k])), _maxdiff(path, ref.paths[k]))
        if diff > ATOL:

            def reference(x, k=k):
                r = snake(torch.from_numpy(x)[None], torch.from_numpy(b[k])[None])
                return np.concatenate([r.paths[0].numpy().ravel(), r.lengths.numpy()])

            spread = _own_spread(reference, a[k])
            ill.append(f"snake {k}: {diff:.3g} (torch's own spread {spread:.3g})")
            assert diff <= NOISE * spread, ill[-1]
    assert len(ill) <= max(1, 0.01 * len(ks)), f"{len(ill)}/{len(ks)} snakes over {ATOL:g}: {ill}"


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


_FIRST_QUERIES = """
import sys, numpy as np, torchmanifold
from torchmanifold import ProjectionConfig, SnakeConfig
from torchmanifold.compiled import CompiledManifold, _numba
from numba.core.registry import CPUDispatcher
kernels = [f for f in vars(_numba).values() if isinstance(f, CPUDispatcher)]
model = torchmanifold.load(sys.argv[1])
cm = CompiledManifold(model, ProjectionConfig(max_step=0.25), SnakeConfig(rtol=1e-4))
before = {f.__name__: len(f.signatures) for f in kernels}
with np.load(sys.argv[2]) as qs:
    x, nodes, dx = qs["project_x"][0], qs["nodes"][:40], float(qs["dx"])
cm.project(x)
cm.snake(nodes[0], nodes[30])
_, _, path = cm.nearest(x, nodes)
cm.walk(path, dx)
after = {f.__name__: len(f.signatures) for f in kernels}
assert after == before, (before, after)
print(sum(before.values()))
"""


@needs_numba
def test_construction_compiles_so_the_first_queries_do_not(tmp_path):
    """A planner's timed solve never pays the JIT: in a fresh process, construction leaves no
    kernel to compile for real queries."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # cold: nothing cached yet
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            _FIRST_QUERIES,
            str(DATA / "mrrt_kick_model.safetensors"),
            str(DATA / "mrrt_kick_queries.npz"),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.split()[-1]) >= 8  # the kernels compiled at construction
