"""The KD-tree indices answer exactly as the linear reference: same vertex, ties, distance."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import (
    RRT,
    FreeEvaluator,
    PlanningProblem,
    RRTConfig,
    VectorKDIndex,
    VectorScanIndex,
    VectorSpace,
    kdtree,
)
from planners.nearest import KDTree


def _points(seed: int, n: int, dim: int, grid: float) -> np.ndarray:
    """Points on a coarse grid (many exact ties and repeated coordinates) or in general position."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (n, dim))
    return np.round(x / grid) * grid if grid > 0 else x


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 400),
    dim=st.integers(1, 6),
    norm=st.sampled_from([1, 2]),
    grid=st.sampled_from([0.0, 0.5, 0.25]),
)
def test_vector_kd_index_answers_as_the_linear_search(seed, n, dim, norm, grid):
    pts = _points(seed, n, dim, grid)
    w = np.random.default_rng(seed + 1).uniform(0.5, 2.0, dim)
    space = VectorSpace(w, norm)
    index = VectorKDIndex(space)
    queries = np.concatenate([_points(seed + 2, 12, dim, grid), pts[: min(n, 4)]])
    for m in sorted({1, n // 3, n // 2, n}):  # a growing prefix of one buffer, as a tree grows
        if m == 0:
            continue
        for q in queries:
            ref, got = space.nearest(q, pts[:m]), index.nearest(q, pts[:m])
            assert (got.index, got.distance) == (ref.index, ref.distance)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 700),
    dim=st.integers(1, 12),
    norm=st.sampled_from([1, 2]),
    grid=st.sampled_from([0.0, 0.5, 0.25]),
)
def test_vector_scan_index_answers_as_the_linear_search(seed, n, dim, norm, grid):
    """Same vertex (ties: the first) and the same distance, bit for bit, as a tree grows past
    the index's buffer (256 rows)."""
    pts = _points(seed, n, dim, grid)
    w = np.random.default_rng(seed + 1).uniform(0.5, 2.0, dim)
    space = VectorSpace(w, norm)
    index = VectorScanIndex(space)
    queries = np.concatenate([_points(seed + 2, 8, dim, grid), pts[: min(n, 3)]])
    for m in sorted({1, n // 3, n // 2, n}):
        if m == 0:
            continue
        for q in queries:
            ref, got = space.nearest(q, pts[:m]), index.nearest(q, pts[:m])
            assert (got.index, got.distance) == (ref.index, ref.distance)


@pytest.mark.parametrize("norm", [1, 2])
@pytest.mark.parametrize(
    "nodes, query",
    [
        ([[1e200, 0.0], [0.0, 0.0], [3e200, 1.0]], [2e200, 0.0]),  # squares overflow
        ([[1.0, 0.0], [0.0, np.nan], [0.5, 0.5]], [0.4, 0.4]),  # a NaN vertex
        ([[1.0, 0.0], [0.0, 1.0]], [np.nan, 0.0]),  # a NaN query
        ([[1e-200, 0.0], [0.0, 0.0], [3e-200, 0.0]], [2e-200, 0.0]),  # subnormal squares
        ([[0.5, 0.5], [0.25, 0.5], [0.5, 0.5]], [0.5, 0.5]),  # the query is a vertex, twice
    ],
)
def test_vector_scan_index_answers_as_the_linear_search_at_the_edges(norm, nodes, query):
    nodes, query = np.array(nodes), np.array(query)
    space = VectorSpace(np.array([1.0, 3.0]), norm)
    ref, got = space.nearest(query, nodes), VectorScanIndex(space).nearest(query, nodes)
    assert got.index == ref.index
    assert got.distance == ref.distance or np.isnan(got.distance) and np.isnan(ref.distance)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 500),
    dim=st.integers(1, 10),
    k=st.integers(1, 12),
    grid=st.sampled_from([0.0, 0.5]),
)
def test_chord_knn_is_the_stable_argsort_prefix(seed, n, dim, k, grid):
    """The k chord-nearest rows, ordered by chord then index: the compiled kernel's order."""
    pts = _points(seed, n, dim, grid)
    tree = KDTree(None, 0)
    tree.sync(pts)
    for q in _points(seed + 3, 8, dim, grid):
        chord = np.array([kdtree._chord(q, pts, i) for i in range(n)])  # the kernel's sums
        want = np.argsort(chord, kind="mergesort")[:k]
        idx, d = tree.knn(q, k)
        assert idx.tolist() == want.tolist()
        assert d.tolist() == chord[want].tolist()


@pytest.mark.parametrize("kind", [VectorKDIndex, VectorScanIndex])
def test_an_index_starts_afresh_on_a_shorter_vertex_set(kind):
    space = VectorSpace(np.ones(3), 2)
    index = kind(space)
    a, b = _points(0, 200, 3, 0.0), _points(1, 150, 3, 0.0)
    q = np.zeros(3)
    index.nearest(q, a)
    assert index.nearest(q, b).index == space.nearest(q, b).index


@pytest.mark.parametrize("norm", [1, 2])
def test_crrt_grows_the_same_tree_with_either_index(norm):
    problem = PlanningProblem(
        start=np.zeros(4), goal=np.full(4, 5.0), lower=-np.ones(4), upper=np.ones(4) * 6,
        tolerance=1e-6,
    )
    trees = []
    for kind in ("linear", "kdtree", "auto"):
        cfg = RRTConfig(step_size=0.2, max_iterations=600, norm=norm, nearest_index=kind)
        trees.append(RRT(problem, FreeEvaluator(), cfg).solve())
    for other in trees[1:]:
        assert other.vertices.tolist() == trees[0].vertices.tolist()
        assert other.parents.tolist() == trees[0].parents.tolist()
