"""The float32 screen of planners.scan: its error bound holds (checked in exact arithmetic) and
it returns the same candidates as the float64 screen, on adversarial near-ties."""

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planners import scan

_near_ties = {
    "seed": st.integers(0, 2**32 - 1),
    "n": st.integers(1, 300),
    "dim": st.integers(1, 12),
    "norm": st.sampled_from([1, 2]),
    "scale": st.sampled_from([1.0, 1e3, 1e-3, 1e-40, 1e-310, 1e12]),
    "spread": st.sampled_from([1e-5, 1e-7, 1e-8, 1e-10, 0.0]),
    "wide": st.booleans(),
}


def _near_tie_case(seed, n, dim, scale, spread, wide):
    """Rows that differ from one point by far less than float32 resolves (some duplicated),
    a query beside them (or one of them) and weights (or weights over six decades)."""
    rng = np.random.default_rng(seed)
    base = rng.uniform(-scale, scale, dim)
    nodes = base + rng.normal(0.0, 1.0, (n, dim)) * scale * spread
    nodes[rng.integers(0, n, n // 4)] = nodes[0]
    pick = rng.integers(0, 3)
    query = nodes[n // 2].copy() if pick == 0 else base + rng.normal(0, 1, dim) * scale * spread
    w = 10.0 ** rng.uniform(-3, 3, dim) if wide else rng.uniform(0.5, 2.0, dim)
    return nodes, query, w


def _screen32(nodes, query, w, norm):
    """The float32 screen of every row (squares for norm 2) and the bound E' (-1: not taken)."""
    n, dim = nodes.shape
    cols = np.empty((dim, n), dtype=np.float32)
    colmax = np.zeros(dim)
    scan.copy_rows(cols, colmax, nodes, 0)
    e = scan._bound32(colmax, query, w, norm)
    blk = np.empty(scan.BLOCK, dtype=np.float32)
    a = np.empty(n)
    q32, w32 = query.astype(np.float32), w.astype(np.float32)
    for a0 in range(0, n, scan.BLOCK):
        rows = min(scan.BLOCK, n - a0)
        scan._block32(cols, a0, rows, q32, w32, norm, blk)
        a[a0 : a0 + rows] = blk[:rows]
    return a, e


def _within(a2, e, r2, k):
    """sqrt(a2) within (1 -+ k) sqrt(r2) -+ e, decided in rationals without square roots."""
    # sqrt(a2) <= (1 + k) sqrt(r2) + e: (sqrt(a2) - e)^2 <= (1 + k)^2 r2 where sqrt(a2) > e
    up = a2 + e * e - (1 + k) ** 2 * r2
    # (1 - k) sqrt(r2) <= sqrt(a2) + e: (1 - k)^2 r2 <= (sqrt(a2) + e)^2
    down = (1 - k) ** 2 * r2 - a2 - e * e
    up_ok = a2 <= e * e or up <= 0 or up * up <= 4 * e * e * a2
    return up_ok and (down <= 0 or down * down <= 4 * e * e * a2)


@settings(max_examples=30, deadline=None)
@given(**_near_ties)
def test_the_float32_screen_lies_within_its_bound_of_the_exact_distance(
    seed, n, dim, norm, scale, spread, wide
):
    """|a - r| <= K r + E' for every row, r the exact distance (in rationals)."""
    nodes, query, w = _near_tie_case(seed, min(n, 40), dim, scale, spread, wide)
    a, e = _screen32(nodes, query, w, norm)
    if e < 0:
        return  # the float64 screen runs instead
    kappa = (dim + 8) * 2.0**-24 / (1.0 - (dim + 8) * 2.0**-24)
    k, e = Fraction((1.0 + kappa) ** 2 - 1.0), Fraction(e)
    for i, row in enumerate(nodes):
        pairs = zip(row, query, w, strict=True)
        terms = [(Fraction(x) - Fraction(y)) * Fraction(wj) for x, y, wj in pairs]
        if norm == 1:
            r = sum(abs(t) for t in terms)
            assert (1 - k) * r - e <= Fraction(a[i]) <= (1 + k) * r + e
        else:
            assert _within(Fraction(a[i]), e, sum(t * t for t in terms), k)


def _float64_candidates(nodes, query, w, norm, rtol):
    """The float64 screen's candidates: each row's terms summed in coordinate order (NumPy,
    elementwise: the same IEEE operations), the rows within the bound of the least."""
    acc = np.zeros(len(nodes))
    for j in range(nodes.shape[1]):
        t = np.abs(nodes[:, j] - query[j]) * w[j]
        acc = acc + (t if norm == 1 else t * t)
    d = acc.min() if norm == 1 else np.sqrt(acc.min())
    lim = d * (1.0 + rtol) + scan.SLACK
    if norm == 2:
        lim = lim * lim * (1.0 + rtol)
    return np.flatnonzero(acc <= lim)


def _candidates(nodes, query, w, norm):
    c, dim = nodes.shape
    out = np.empty(c, dtype=np.int64)
    m = scan.candidates(
        np.empty((dim, c), dtype=np.float32), np.zeros(dim), 0, nodes, query, w, norm, 1e-9,
        np.empty(c), out, np.empty(dim), np.empty(c // scan.BLOCK + 1, dtype=np.float32),
        np.empty(scan.BLOCK, dtype=np.float32),
    )  # fmt: skip
    return out[:m].tolist()


@settings(max_examples=40, deadline=None)
@given(**_near_ties)
def test_the_screen_keeps_exactly_the_float64_screens_candidates(
    seed, n, dim, norm, scale, spread, wide
):
    nodes, query, w = _near_tie_case(seed, n, dim, scale, spread, wide)
    with np.errstate(over="ignore", under="ignore"):
        want = _float64_candidates(nodes, query, w, norm, 1e-9)
    assert _candidates(nodes, query, w, norm) == want.tolist()


def test_coordinates_beyond_float32_with_tiny_weights_are_screened_in_float64():
    """1e39 overflows float32 while its weighted terms (w = 1e-30) are small."""
    nodes = np.array([[3e39, 0.0], [1e39, 0.0], [2.5e39, 1.0]])
    query, w = np.array([2e39, 0.0]), np.array([1e-30, 1e-30])
    for norm in (1, 2):
        want = _float64_candidates(nodes, query, w, norm, 1e-9).tolist()
        assert _candidates(nodes, query, w, norm) == want == [2]
