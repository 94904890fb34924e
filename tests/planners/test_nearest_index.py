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


def test_an_index_starts_afresh_on_a_shorter_vertex_set():
    space = VectorSpace(np.ones(3), 2)
    index = VectorKDIndex(space)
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
