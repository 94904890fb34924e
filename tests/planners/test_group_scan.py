"""planners.group_scan: the screen over spatial groups keeps exactly the rows the screen of every
row keeps, and the index that uses it answers as the linear search."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import VectorSpace, group_scan, scan
from planners.nearest import VectorScanIndex


def _scratch(n, dim):
    return (
        np.empty((dim, n), dtype=np.float32), np.zeros(dim), 0, np.empty(n),
        np.empty(n, dtype=np.int64), np.empty(dim), np.empty(n // scan.BLOCK + 2, np.float32),
        np.empty(scan.BLOCK, dtype=np.float32),
    )  # fmt: skip


def _plain(nodes, q, w, norm):
    cols, colmax, k, acc, out, diff, bmin, blk = _scratch(*nodes.shape)
    m = scan.candidates(cols, colmax, k, nodes, q, w, norm, 1e-9, acc, out, diff, bmin, blk)
    return m, out[: max(m, 0)].tolist(), diff.tolist()


def _grouped(nodes, n_grouped, q, w, norm):
    n, dim = nodes.shape
    cap = n_grouped // scan.BLOCK + 2
    perm, starts = np.empty(n_grouped, np.int64), np.empty(cap, np.int64)
    gmin, gmax = np.empty((dim, cap)), np.empty((dim, cap))
    gcols = np.empty((cap, dim, scan.BLOCK), np.float32)
    g = group_scan.build(nodes, n_grouped, perm, starts, gmin, gmax, gcols)
    assert sorted(perm.tolist()) == list(range(n_grouped))
    assert max(np.diff(starts[: g + 1])) <= scan.BLOCK
    cols, colmax, k, acc, out, diff, bmin, blk = _scratch(n, dim)
    m = group_scan.candidates_grouped(
        cols, colmax, k, nodes, q, w, norm, 1e-9, acc, out, diff, bmin, blk,
        gcols, perm, starts, g, n_grouped, gmin, gmax, np.empty(cap), np.empty(cap, np.float32),
    )  # fmt: skip
    return m, out[: max(m, 0)].tolist(), diff.tolist()


def _cloud(seed, n, dim, kind):
    """A random-walk tree-like cloud, one with near-ties (rows a hair apart, duplicates), or one
    on a coarse grid (exact ties)."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(0.0, 0.05, (n, dim)), axis=0)
    if kind == "near-ties":
        x = x[:1] + rng.normal(0.0, 1e-9, (n, dim))
        x[rng.integers(0, n, n // 4)] = x[0]
    elif kind == "grid":
        x = np.round(x * 4) / 4
    return x


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 1200),
    dim=st.integers(1, 12),
    norm=st.sampled_from([1, 2]),
    kind=st.sampled_from(["walk", "near-ties", "grid"]),
    tail=st.integers(0, 300),
    wide=st.booleans(),
)
def test_the_grouped_screen_keeps_the_plain_screens_rows(seed, n, dim, norm, kind, tail, wide):
    rng = np.random.default_rng(seed + 1)
    nodes = _cloud(seed, n + tail, dim, kind)
    w = 10.0 ** rng.uniform(-3, 3, dim) if wide else rng.uniform(0.5, 2.0, dim)
    queries = [nodes[rng.integers(0, len(nodes))], nodes.mean(0) + rng.normal(0, 1, dim)]
    queries.append(nodes[0] + rng.normal(0, 1e-9, dim))
    for q in queries:
        assert _grouped(nodes, n, q, w, norm) == _plain(nodes, q, w, norm)


def test_the_grouped_screen_falls_back_where_the_float32_bound_fails():
    nodes = _cloud(0, 600, 3, "walk")
    nodes[17, 1] = np.nan
    q, w = np.zeros(3), np.ones(3)
    assert _grouped(nodes, 500, q, w, 2) == _plain(nodes, q, w, 2)
    huge = _cloud(1, 600, 3, "walk") * 1e20
    assert _grouped(huge, 500, q, w, 1) == _plain(huge, q, w, 1)


def test_the_index_regroups_as_the_tree_grows_and_answers_as_the_linear_search():
    space = VectorSpace(np.array([1.0, 2.0, 0.5, 1.0]), 2)
    index = VectorScanIndex(space)
    index.GROUP_FROM = 300  # group small trees too
    nodes = _cloud(3, 2000, 4, "walk")
    rng = np.random.default_rng(4)
    regroups = set()
    for m in range(1, len(nodes) + 1, 7):
        q = nodes[:m].mean(0) + rng.normal(0, 0.5, 4)
        ref, got = space.nearest(q, nodes[:m]), index.nearest(q, nodes[:m])
        assert (got.index, got.distance) == (ref.index, ref.distance)
        regroups.add(index._n_grouped)
    assert len(regroups) > 5  # it regrouped along the way
