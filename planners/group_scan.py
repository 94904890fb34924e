"""Numba kernels of cRRT's nearest-vertex screen on large trees: the float32 screen of
:mod:`planners.scan`, over spatial groups of vertices visited nearest box first, so that groups
which cannot hold a candidate are never screened.

The vertices indexed so far are cut (:func:`build`) by recursive median splits along the widest
coordinate into groups of at most ``scan.BLOCK`` rows, each with its float64 bounding box, and
copied, group by group, into a float32 transposed array of their own. The rows appended since
(the tail) are screened as :func:`planners.scan.candidates` screens every row. A query
(:func:`candidates_grouped`) screens the tail, then the group of the nearest box, then every other
group whose box does not lie so far that none of its rows can be a candidate.

Why the answer is the linear screen's, row for row. Let LB be a group's computed box distance
(a lower bound of every row's exact distance r to within a relative (D + 5) 2**-53, covered by
the factor ``1 - c``, c = max(1e-12, (D + 8) 2**-52)), and K, E' the float32 screen's bound of
:mod:`planners.scan` (``|a - r| <= K r + E'`` for a row's screened distance a). Every row of the
group has ``a >= (1 - K) LB (1 - c) - E' = L``. The screen keeps the rows with ``a <= t``
(norm 1) or ``a**2 <= t**2 (1 + 1e-12)`` (norm 2), t (:func:`planners.scan.threshold`) an
increasing function of the least screened value lo; a group is skipped where
``L > t (1 + 1e-12)``, so none of its rows is kept and none lies below lo (t >= a_lo). lo only
falls as groups are screened, so a group skipped once would be skipped at the end: the least
screened value, the threshold and the rows kept are those of the screen of every row. The kept
rows are sorted by index and settled exactly as
:func:`planners.scan.candidates` settles them.

Strict IEEE arithmetic (no fastmath), compiled code cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .scan import (
    BLOCK,
    _block32,
    _bound32,
    _least,
    _row64,
    _settle64,
    candidates,
    copy_rows,
    relative_bound,
    threshold,
)
from .torch_norm import NONE, norm2

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def build(nodes, n, perm, starts, gmin, gmax, gcols):
    """Group rows ``0:n`` of nodes (N, D).

    Args:
        nodes: (N, D) float64 vertices.
        n: rows to group.
        perm: (>= n,) int64, out: the rows in group order (group g is
            ``perm[starts[g]:starts[g + 1]]``).
        starts: (>= n // BLOCK + 2,) int64, out: each group's first position in perm.
        gmin, gmax: (D, >= groups) float64, out: each group's bounding box, group g in column g.
        gcols: (>= groups, D, BLOCK) float32, out: group g's rows, transposed, in gcols[g]
            (its k-th row, perm[starts[g] + k], in column k).

    Returns:
        The number of groups.
    """
    dim = nodes.shape[1]
    for i in range(n):
        perm[i] = i
    pts = np.empty((n, dim))  # moved with perm: the splits read it in order
    for i in range(n):
        for j in range(dim):
            pts[i, j] = nodes[i, j]
    size = 2 * (n // BLOCK) + 64
    stack = np.empty((size, 2), dtype=np.int64)
    box = np.empty((size, 2, dim))  # each range's box: exact at the root, then the cuts'
    for j in range(dim):
        box[0, 0, j], box[0, 1, j] = np.inf, -np.inf
    for k in range(n):
        for j in range(dim):
            box[0, 0, j], box[0, 1, j] = min(box[0, 0, j], pts[k, j]), max(box[0, 1, j], pts[k, j])
    stack[0, 0], stack[0, 1] = 0, n
    top = 1
    n_groups = 0
    while top > 0:
        top -= 1
        a, b = stack[top, 0], stack[top, 1]
        if b - a <= BLOCK:
            starts[n_groups] = a
            n_groups += 1
            continue
        best, widest = 0, -1.0
        for j in range(dim):
            if box[top, 1, j] - box[top, 0, j] > widest:
                best, widest = j, box[top, 1, j] - box[top, 0, j]
        half = ((b - a + 1) // 2 + BLOCK - 1) // BLOCK * BLOCK  # groups stay full
        _select(perm, pts, a, b, a + half, best)
        cut = pts[a + half, best]
        for j in range(dim):
            box[top + 1, 0, j], box[top + 1, 1, j] = box[top, 0, j], box[top, 1, j]
        box[top, 0, best] = cut  # the upper half (cut later) lies at or above the cut
        box[top + 1, 1, best] = cut
        stack[top, 0], stack[top, 1] = a + half, b
        stack[top + 1, 0], stack[top + 1, 1] = a, a + half
        top += 2
    # the lower half of every range is cut first, so the groups came in position order
    starts[n_groups] = n
    for g in range(n_groups):
        for j in range(dim):
            gmin[j, g], gmax[j, g] = np.inf, -np.inf
        for k in range(starts[g], starts[g + 1]):
            for j in range(dim):
                x = pts[k, j]
                gcols[g, j, k - starts[g]] = x
                gmin[j, g] = min(gmin[j, g], x)
                gmax[j, g] = max(gmax[j, g], x)
    return n_groups


@njit(**_JIT)
def _select(perm, pts, a, b, k, j):
    """Reorder rows a:b of pts (N, D) and perm alike so that rows a:k have coordinate j at most
    that of any row of k:b (quickselect, median-of-three pivots; O(b - a) expected)."""
    lo, hi = a, b - 1
    dim = pts.shape[1]
    while lo < hi:
        mid = (lo + hi) // 2
        x, y, z = pts[lo, j], pts[mid, j], pts[hi, j]
        pivot = max(min(x, y), min(max(x, y), z))
        i, r = lo, hi
        while i <= r:
            while pts[i, j] < pivot:
                i += 1
            while pts[r, j] > pivot:
                r -= 1
            if i <= r:
                perm[i], perm[r] = perm[r], perm[i]
                for c in range(dim):
                    pts[i, c], pts[r, c] = pts[r, c], pts[i, c]
                i += 1
                r -= 1
        # rows lo:r + 1 <= pivot <= rows i:hi + 1, and rows r + 1:i equal the pivot
        if k <= r:
            hi = r
        elif k >= i:
            lo = i
        else:
            return


@njit(**_JIT)
def _heapsort(a, m):
    """Sort a[:m] ascending in place (a plain heapsort: compiles in a fraction of np.sort's
    time; the candidates are few but may be many)."""
    for start in range(m // 2 - 1, -1, -1):
        _sift(a, start, m)
    for end in range(m - 1, 0, -1):
        a[0], a[end] = a[end], a[0]
        _sift(a, 0, end)


@njit(**_JIT)
def _sift(a, i, m):
    while True:
        c = 2 * i + 1
        if c >= m:
            return
        if c + 1 < m and a[c + 1] > a[c]:
            c += 1
        if a[i] >= a[c]:
            return
        a[i], a[c] = a[c], a[i]
        i = c


@njit(**_JIT)
def _box_distances(q, gmin, gmax, n_groups, w, norm, out):
    """The weighted distance from q (D,) to each group's box (gmin, gmax: (D, G)) into
    out[:n_groups], each summed over the coordinates in order."""
    for g in range(n_groups):
        out[g] = 0.0
    for j in range(q.shape[0]):
        qj, wj = q[j], w[j]
        lo, hi = gmin[j, :n_groups], gmax[j, :n_groups]
        for g in range(n_groups):
            gap = max(max(lo[g] - qj, qj - hi[g]), 0.0) * wj
            out[g] += gap if norm == 1 else gap * gap
    if norm == 2:
        for g in range(n_groups):
            out[g] = math.sqrt(out[g])


@njit(**_JIT)
def candidates_grouped(
    cols, colmax, n_copied, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk,
    gcols, perm, starts, n_groups, n_grouped, gmin, gmax, glb, gscreen,
):  # fmt: skip
    """:func:`planners.scan.candidates` (the same arguments first, the same return) for nodes
    whose rows ``0:n_grouped`` were grouped by :func:`build` (gcols, perm, starts, n_groups,
    gmin, gmax); glb and gscreen are (>= n_groups,) float64 and float32 scratch."""
    n = nodes.shape[0]
    copy_rows(cols, colmax, nodes, n_copied)
    e = _bound32(colmax, q, w, norm)
    if e < 0.0 or n_groups == 0:  # the float32 bound does not hold: the plain screen decides
        return candidates(cols, colmax, n, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk)
    q32, w32 = q.astype(np.float32), w.astype(np.float32)
    dim = len(w)
    big_k = relative_bound(dim)
    c_lb = max(1e-12, (dim + 8) * 2.0**-52)  # the box distances' rounding, for any D
    lo = np.float32(np.inf)
    n_tail = (n - n_grouped + BLOCK - 1) // BLOCK
    for b in range(n_tail):  # the rows appended since the grouping, as the plain screen
        a0 = n_grouped + b * BLOCK
        _block32(cols, a0, min(BLOCK, n - a0), q32, w32, norm, blk)
        bmin[b] = _least(blk)
        if bmin[b] < lo:
            lo = bmin[b]
    _box_distances(q, gmin, gmax, n_groups, w, norm, glb)
    first = 0  # the nearest box first: its rows bring the threshold near its final value
    for g in range(1, n_groups):
        if glb[g] < glb[first]:
            first = g
    for g in range(n_groups):
        gscreen[g] = np.inf  # not screened
    t_skip = threshold(lo, e, big_k, rtol, norm) * (1.0 + 1e-12) if lo < np.inf else np.inf
    for r in range(-1, n_groups):
        g = first if r < 0 else r
        if r == first:
            continue
        if (1.0 - big_k) * glb[g] * (1.0 - c_lb) - e > t_skip:
            continue  # no row of this group is a candidate, nor will be
        a0 = starts[g]
        _block32(gcols[g], 0, starts[g + 1] - a0, q32, w32, norm, blk)
        gscreen[g] = _least(blk)
        if gscreen[g] < lo:
            lo = gscreen[g]
            t_skip = threshold(lo, e, big_k, rtol, norm) * (1.0 + 1e-12)
    t = threshold(lo, e, big_k, rtol, norm)
    thr = t if norm == 1 else t * t * (1.0 + 1e-12)
    m = 0
    for b in range(n_tail):
        if np.float64(bmin[b]) <= thr:
            a0 = n_grouped + b * BLOCK
            rows = min(BLOCK, n - a0)
            _block32(cols, a0, rows, q32, w32, norm, blk)
            for i in range(rows):
                if np.float64(blk[i]) <= thr:
                    out[m] = a0 + i
                    m += 1
    for g in range(n_groups):
        if np.float64(gscreen[g]) <= thr:
            a0 = starts[g]
            rows = starts[g + 1] - a0
            _block32(gcols[g], 0, rows, q32, w32, norm, blk)
            for i in range(rows):
                if np.float64(blk[i]) <= thr:
                    out[m] = perm[a0 + i]
                    m += 1
    if m > 1:  # the plain screen finds its candidates in row order
        _heapsort(out, m)
    for k in range(m):
        acc[k] = _row64(nodes, out[k], q, w, norm)
    return _settle64(nodes, q, w, norm, rtol, acc, out, m, diff)


@njit(**_JIT)
def nearest_one_grouped(
    cols, colmax, n_copied, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk,
    gcols, perm, starts, n_groups, n_grouped, gmin, gmax, glb, gscreen, form, dist,
):  # fmt: skip
    """:func:`candidates_grouped`, and the distance of a single candidate as
    :func:`planners.scan.nearest_one` computes it."""
    m = candidates_grouped(
        cols, colmax, n_copied, nodes, q, w, norm, rtol, acc, out, diff, bmin, blk,
        gcols, perm, starts, n_groups, n_grouped, gmin, gmax, glb, gscreen,
    )  # fmt: skip
    if m == 1 and norm == 2 and form != NONE:
        dist[0] = norm2(diff, form)
    return m
