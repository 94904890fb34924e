"""Numba kernel of cRRT's linear nearest-vertex screen: every vertex's weighted distance in one
compiled pass over a float32, transposed (D, N) copy of the vertices, and the rows that may be
least.

Two stages. The float32 screen (8 rows per AVX2 instruction, half the memory of float64) runs
over blocks of ``BLOCK`` rows: a block's D coordinates are accumulated into a block buffer that
stays in L1, and only the block's least value is kept. Its candidates (every row within the
screen's error bound of the least) are then screened again in float64 from the vertices
themselves, each row's terms summed in coordinate order, and those within ``rtol`` of the least
float64 screen are returned: the very rows a float64 screen of every row returns (the path
taken where the float32 screen's bound does not hold).

Why this is only a screen: :class:`~planners.VectorSpace` defines its distances by a torch
reduction, whose summation order is torch's (and its CPU's) own. A computed sum of nonnegative
terms lies within a relative ``(D + 5) * 2**-53`` of the exact one in any order, so every row
whose torch distance is least lies within ``rtol`` (1e-9: far above that for any D below 1e6)
of the least float64 screen. The caller settles those rows in torch.

The float32 screen's bound. Let r be a row's exact distance, v_j = (x_j - q_j) w_j its exact
terms, u = 2**-24, eta = 2**-150 (half the least float32 subnormal) and gamma_k = k u / (1 - k u).
Rounding x, q, w to float32 errs by at most ``u |.| + eta`` (w kept normal, >= 1e-30); a float32
difference, product, square or sum errs by a relative u (a difference or a sum in the subnormal
range is exact; a product or a square there errs by at most eta). So each computed term t_j
satisfies ``|t_j - v_j| <= gamma_3 |v_j| + e_j`` with
``e_j = ((u (M_j + |q_j|) + 2 eta) w_j + eta) (1 + gamma_3)``, M_j the largest |x_j| of any
vertex. By the triangle inequality of the norm, ``||t|| = ||v|| +- (gamma_3 r + E)``, E the
same norm of e. The sum of D nonnegative squares (norm 2) or terms (norm 1) errs by a relative
gamma_D, plus 2 D eta for the squares' underflow (norm 2: at most ``S = sqrt(4 D eta)`` in
distance units). So, with ``kappa = gamma_(D+8)`` and ``K = (1 + kappa)**2 - 1``, the screened
distance a (the float32 sum, its square root taken exactly for norm 2) satisfies
``|a - r| <= K r + E'``, ``E' = (1 + kappa) E + S``. The path is taken only where no coordinate
is NaN or infinite and ``M_j + |q_j|``, ``(M_j + |q_j|) w_j`` and ``w_j`` are at most 1e15 for
every j, so no float32 coordinate, term or sum overflows (D below 1e8), and only for
``(D + 8) u < 0.01``.

Which rows it keeps. Let k be the row of least float64 screen s (the rows returned lie within
``(1 + rtol)**3 (1 + 1e-9) = F`` times r_k, plus 3 ``SLACK``, in exact distance: the float64
sums err by a relative gamma_(D+5) of float64, below 1e-10 for D below 1e6), and lo the row of
least float32 screen a. Then ``r_k <= (1 + 1e-9) r_lo`` and ``r_lo <= (a_lo + E') / (1 - K)``,
so every row the float64 screen returns has
``a <= (1 + K) / (1 - K) F (a_lo + E') + E' + 4 SLACK = T``; the screen keeps every row with
``a <= T (1 + 1e-12)`` (the last factor: the float64 rounding of T's few positive terms), in
squares for norm 2. tests/planners/test_scan_bound.py checks the bound on adversarial near-ties.

Strict IEEE arithmetic (no fastmath), compiled code cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .torch_norm import NONE, norm2

SLACK = 1e-140
"""Absolute slack of the float64 screen's bound [distance units]: squared (1e-280) still far
above subnormal rounding (about 5e-324 per operation), where relative bounds fail."""
HUGE = 1e150
"""A least screened distance above this (squares near overflow), or a NaN anywhere, gives up
the screen: the caller settles every row."""
BLOCK = 128
"""Rows per block of the float32 screen (its buffer, 512 bytes, stays in L1)."""
LIMIT32 = 1e15
"""The float32 screen runs only where every weighted |coordinate| + |query| is at most this."""
_U32 = 2.0**-24
_ETA32 = 2.0**-150

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def copy_rows(cols, colmax, nodes, n_copied):
    """Append rows ``n_copied:`` of nodes (N, D) to cols (D, C) float32, updating colmax (D,),
    the largest |coordinate| per column (NaN once any coordinate of the column is NaN)."""
    n, dim = nodes.shape
    for i in range(n_copied, n):
        for j in range(dim):
            x = nodes[i, j]
            cols[j, i] = x
            a, c = abs(x), colmax[j]
            if a > c or a != a:
                colmax[j] = a


@njit(**_JIT)
def _block32(cols, a0, m, q32, w32, norm, blk):
    """The float32 screen of rows ``a0:a0+m`` into blk[:m] (squares for norm 2), inf beyond."""
    for i in range(BLOCK):
        blk[i] = 0.0
    for j in range(cols.shape[0]):
        qj, wj = q32[j], w32[j]
        c = cols[j, a0 : a0 + m]
        if norm == 1:
            for i in range(m):
                blk[i] += abs(c[i] - qj) * wj
        else:
            for i in range(m):
                t = (c[i] - qj) * wj
                blk[i] += t * t
    for i in range(m, BLOCK):
        blk[i] = np.inf


@njit(**_JIT)
def _least(blk):
    """The least of blk (BLOCK,), no NaN, in 8 lanes (min is exact in any order)."""
    for k in range(8, BLOCK, 8):
        for t in range(8):
            x, y = blk[k + t], blk[t]
            blk[t] = x if x < y else y  # a select, not a branch: vectorised
    lo = blk[0]
    for t in range(1, 8):
        if blk[t] < lo:
            lo = blk[t]
    return lo


@njit(**_JIT)
def _row64(nodes, i, q, w, norm):
    """Row i's float64 screen, terms summed in coordinate order (squares for norm 2)."""
    s = 0.0
    for j in range(nodes.shape[1]):
        if norm == 1:
            s += abs(nodes[i, j] - q[j]) * w[j]
        else:
            u = (nodes[i, j] - q[j]) * w[j]
            s += u * u
    return s


@njit(**_JIT)
def _bound32(colmax, q, w, norm):
    """E' of the module's bound [distance units], or -1.0 where the float32 screen may not run."""
    dim = len(w)
    if not (dim + 8) * _U32 < 0.01:
        return -1.0
    kappa = (dim + 8) * _U32 / (1.0 - (dim + 8) * _U32)
    g3 = 3 * _U32 / (1.0 - 3 * _U32)
    e = 0.0
    for j in range(dim):
        span = colmax[j] + abs(q[j])
        if not (span <= LIMIT32 and span * w[j] <= LIMIT32 and 1e-30 <= w[j] <= LIMIT32):
            return -1.0  # NaN, inf, a float32 overflow or a subnormal weight
        ej = ((_U32 * (colmax[j] + abs(q[j])) + 2 * _ETA32) * w[j] + _ETA32) * (1.0 + g3)
        e += ej if norm == 1 else ej * ej
    if norm == 2:
        e = math.sqrt(e)
    return ((1.0 + kappa) * e + math.sqrt(4.0 * dim * _ETA32)) * (1.0 + 1e-6)


@njit(**_JIT)
def relative_bound(dim):
    """K of the module's bound, ``(1 + kappa)**2 - 1`` with ``kappa = gamma_(D+8)``."""
    kappa = (dim + 8) * _U32 / (1.0 - (dim + 8) * _U32)
    return (1.0 + kappa) ** 2 - 1.0


@njit(**_JIT)
def threshold(lo, e, big_k, rtol, norm):
    """T of the module (distance units) for the least float32 screen lo (squares for norm 2),
    E' = e and K = big_k: every row the float64 screen returns is screened at most T."""
    f = (1.0 + rtol) ** 3 * (1.0 + 1e-9)
    a_lo = np.float64(lo) if norm == 1 else math.sqrt(np.float64(lo))
    return ((1.0 + big_k) / (1.0 - big_k) * f * (a_lo + e) + e + 4 * SLACK) * (1.0 + 1e-12)


@njit(**_JIT)
def _settle64(nodes, q, w, norm, rtol, acc, out, m, diff):
    """The rows of out[:m] (ascending, among them a row of least float64 screen acc[:m]) within
    rtol of the least, into out[:return]; -1 for a NaN or a least distance above HUGE."""
    lo = np.inf
    for k in range(m):
        a = acc[k]
        if a < lo:
            lo = a
        elif a != a:  # NaN: the reference's torch argmin over all rows decides
            return -1
    d = lo if norm == 1 else math.sqrt(lo)
    if not d <= HUGE:
        return -1
    lim = d * (1.0 + rtol) + SLACK
    if norm == 2:
        lim = lim * lim * (1.0 + rtol)  # in squares, with room for the squaring's rounding
    kept = 0
    for k in range(m):
        if acc[k] <= lim:
            out[kept] = out[k]
            kept += 1
    first = out[0]
    for j in range(nodes.shape[1]):
        diff[j] = abs(q[j] - nodes[first, j]) * w[j]
    return kept


@njit(**_JIT)
def candidates(cols, colmax, n_copied, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk):
    """The rows of nodes that may be nearest to q under the weighted L1 (norm 1) or L2 (norm 2)
    metric.

    Args:
        cols: (D, C) float32, the vertices' coordinates, vertex i in column i (C >= N); the
            first ``n_copied`` columns already hold rows of nodes, the others are copied here.
        colmax: (D,) the largest |coordinate| per column of the copied rows (updated here).
        n_copied: how many rows of nodes cols holds.
        nodes: (N, D) the vertices.
        q: (D,) the query.
        w: (D,) the positive weights.
        norm: 1 or 2.
        rtol: relative margin of the float64 screen's bound (see the module).
        acc: (C,) scratch.
        out: (C,) int64: the candidate rows, ascending, in ``out[:m]``.
        diff: (D,): ``|q - vertex| * w`` of the first candidate, elementwise (each element one
            correctly rounded IEEE operation, so bit-equal to NumPy's and torch's).
        bmin: (C // BLOCK + 1,) float32 scratch.
        blk: (BLOCK,) float32 scratch.

    Returns:
        m, the number of candidates (-1: a NaN, or a least distance above ``HUGE``: settle all).
    """
    n = nodes.shape[0]
    copy_rows(cols, colmax, nodes, n_copied)
    e = _bound32(colmax, q, w, norm)
    if e < 0.0:  # the float32 bound does not hold: screen every row in float64
        for i in range(n):
            acc[i] = _row64(nodes, i, q, w, norm)
            out[i] = i
        return _settle64(nodes, q, w, norm, rtol, acc, out, n, diff)
    q32, w32 = q.astype(np.float32), w.astype(np.float32)
    nb = (n + BLOCK - 1) // BLOCK
    lo = np.float32(np.inf)
    for b in range(nb):
        _block32(cols, b * BLOCK, min(BLOCK, n - b * BLOCK), q32, w32, norm, blk)
        bmin[b] = _least(blk)
        if bmin[b] < lo:
            lo = bmin[b]
    t = threshold(lo, e, relative_bound(len(w)), rtol, norm)
    thr = t if norm == 1 else t * t * (1.0 + 1e-12)
    m = 0
    for b in range(nb):
        if np.float64(bmin[b]) <= thr:
            a0 = b * BLOCK
            rows = min(BLOCK, n - a0)
            _block32(cols, a0, rows, q32, w32, norm, blk)
            for i in range(rows):
                if np.float64(blk[i]) <= thr:
                    acc[m] = _row64(nodes, a0 + i, q, w, norm)
                    out[m] = a0 + i
                    m += 1
    return _settle64(nodes, q, w, norm, rtol, acc, out, m, diff)


@njit(**_JIT)
def nearest_one(cols, colmax, n_copied, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk, form,
                dist):  # fmt: skip
    """:func:`candidates`, and where it found one row and ``form`` is a form of
    :mod:`planners.torch_norm` (norm 2 only), that row's distance into dist[0]: torch's norm of
    diff, computed inline. Returns m as :func:`candidates` does."""
    m = candidates(cols, colmax, n_copied, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk)
    if m == 1 and norm == 2 and form != NONE:
        dist[0] = norm2(diff, form)
    return m
