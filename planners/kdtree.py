"""Numba kernels of an incremental KD-tree over a growing vertex set (the logarithmic method).

The vertex set only grows by appending rows. Its rows are cut, in insertion order, into
blocks of ``CHUNK * 2**j`` rows; a full chunk joins the blocks like a carry in a binary
counter (two blocks of one size merge into one of twice the size), and each block is a static,
balanced KD-tree built over its row range. The rows after the last full chunk (fewer than
``CHUNK``) are scanned linearly. Adding a vertex costs amortised O(log^2 n), a query visits
O(log n) blocks.

A block's tree is implicit: ``perm[lo:hi]`` is a permutation of the block's row indices
ordered so that a node over ``perm[a:b]`` has its pivot at ``mid = (a + b) // 2``, the rows of
``perm[a:mid]`` at or below the pivot's coordinate ``sdim[mid]`` and those of
``perm[mid + 1:b]`` at or above it. Nodes of at most ``LEAF`` rows are scanned.

Queries return exact answers: every distance is computed from the row itself (the same
arithmetic as a linear scan), and a subtree is skipped only when the distance of the query
from its splitting plane exceeds the current bound by more than rounding (``PRUNE_RTOL``).

Strict IEEE arithmetic (no fastmath), compiled code cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

CHUNK = 32
"""Rows per smallest block; the tail of fewer rows is scanned linearly."""
LEAF = 8
"""Nodes of at most this many rows are scanned."""
PRUNE_RTOL = 1e-12
"""A subtree is skipped when its plane distance exceeds the bound by this relative margin: far
above the few ulps by which a computed distance may fall below the plane distance."""

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def build(points, perm, sdim, lo, hi):
    """Build the block over rows [lo, hi) of points (N, D) into perm[lo:hi] and sdim[lo:hi]."""
    for i in range(lo, hi):
        perm[i] = i
    stack = [(lo, hi)]
    dim = points.shape[1]
    while len(stack) > 0:
        a, b = stack.pop()
        if b - a <= LEAF:
            continue
        best_j, best_spread = 0, -1.0
        for j in range(dim):
            mn, mx = np.inf, -np.inf
            for r in range(a, b):
                v = points[perm[r], j]
                mn = min(mn, v)
                mx = max(mx, v)
            if mx - mn > best_spread:
                best_spread, best_j = mx - mn, j
        vals = np.empty(b - a)
        for r in range(a, b):
            vals[r - a] = points[perm[r], best_j]
        order = np.argsort(vals, kind="mergesort")
        seg = perm[a:b].copy()
        for r in range(b - a):
            perm[a + r] = seg[order[r]]
        mid = (a + b) // 2
        sdim[mid] = best_j
        stack.append((a, mid))
        stack.append((mid + 1, b))


@njit(**_JIT)
def _chord(q, points, i):
    """The Euclidean distance of q (D,) from row i, summed in coordinate order (as the
    compiled geodesic-nearest kernel computes its chords)."""
    acc = 0.0
    for j in range(q.shape[0]):
        u = q[j] - points[i, j]
        acc += u * u
    return math.sqrt(acc)


@njit(**_JIT)
def _weighted(q, points, i, w, norm):
    """The weighted L1 (norm 1) or L2 (norm 2) distance of q (D,) from row i."""
    acc = 0.0
    if norm == 1:
        for j in range(q.shape[0]):
            acc += abs(q[j] - points[i, j]) * w[j]
        return acc
    for j in range(q.shape[0]):
        u = (q[j] - points[i, j]) * w[j]
        acc += u * u
    return math.sqrt(acc)


@njit(**_JIT)
def _distance(q, points, i, w, norm):
    return _chord(q, points, i) if norm == 0 else _weighted(q, points, i, w, norm)


@njit(**_JIT)
def _offer(d, i, best_d, best_i, k, count):
    """Insert (d, i) into the sorted top list (by distance, then index); returns the count."""
    if count == k:
        last = count - 1
        if d > best_d[last] or (d == best_d[last] and i > best_i[last]):
            return count
        pos = last
    else:
        pos = count
        count += 1
    while pos > 0 and (d < best_d[pos - 1] or (d == best_d[pos - 1] and i < best_i[pos - 1])):
        best_d[pos] = best_d[pos - 1]
        best_i[pos] = best_i[pos - 1]
        pos -= 1
    best_d[pos] = d
    best_i[pos] = i
    return count


@njit(**_JIT)
def _bound(off, w, norm):
    """The metric's lower bound of a cell from the query's per-coordinate offsets off (D,),
    in the compared power (squared for norm 0 and 2)."""
    acc = 0.0
    if norm == 1:
        for j in range(off.shape[0]):
            acc += off[j] * w[j]
    elif norm == 2:
        for j in range(off.shape[0]):
            u = off[j] * w[j]
            acc += u * u
    else:
        for j in range(off.shape[0]):
            acc += off[j] * off[j]
    return acc


@njit(**_JIT)
def _search(points, perm, sdim, blocks, n_blocks, tail, n, q, k, radius, w, norm):
    """Both queries: the k nearest (radius < 0) or all within radius (k ignored).

    A cell's bound is the query's offsets from the cell, one per coordinate (Arya & Mount's
    incremental distance), recomputed from the offsets at each split so that it is a sum of
    rounded terms each at most the true one.
    """
    dim = q.shape[0]
    kk = min(k, n) if radius < 0 else 1
    best_d = np.full(kk, np.inf)
    best_i = np.full(kk, -1, dtype=np.int64)
    found = []
    count = 0
    for i in range(tail, n):
        d = _distance(q, points, i, w, norm)
        if radius < 0:
            count = _offer(d, i, best_d, best_i, kk, count)
        elif d <= radius:
            found.append(i)
    cap = 256
    st_a = np.empty(cap, dtype=np.int64)
    st_b = np.empty(cap, dtype=np.int64)
    st_lb = np.empty(cap)
    st_off = np.zeros((cap, dim))
    off = np.empty(dim)
    for bi in range(n_blocks):
        top = 0
        st_a[0], st_b[0], st_lb[0] = blocks[bi, 0], blocks[bi, 1], 0.0
        st_off[0, :] = 0.0
        while top >= 0:
            a, b, lb = st_a[top], st_b[top], st_lb[top]
            for jj in range(dim):
                off[jj] = st_off[top, jj]
            top -= 1
            if radius < 0:
                if count == kk:
                    lim = best_d[kk - 1] if norm == 1 else best_d[kk - 1] * best_d[kk - 1]
                    if lb > lim * (1.0 + PRUNE_RTOL):
                        continue
            else:
                lim = radius if norm == 1 else radius * radius
                if lb > lim * (1.0 + PRUNE_RTOL):
                    continue
            if b - a <= LEAF:
                for r in range(a, b):
                    i = perm[r]
                    d = _distance(q, points, i, w, norm)
                    if radius < 0:
                        count = _offer(d, i, best_d, best_i, kk, count)
                    elif d <= radius:
                        found.append(i)
                continue
            mid = (a + b) // 2
            i = perm[mid]
            d = _distance(q, points, i, w, norm)
            if radius < 0:
                count = _offer(d, i, best_d, best_i, kk, count)
            elif d <= radius:
                found.append(i)
            j = sdim[mid]
            diff = q[j] - points[i, j]
            old = off[j]
            off[j] = max(abs(diff), old)
            far = _bound(off, w, norm)
            off[j] = old
            if diff < 0:  # the query lies below the plane: the lower half first (pushed last)
                fa, fb, na, nb = mid + 1, b, a, mid
            else:
                fa, fb, na, nb = a, mid, mid + 1, b
            top += 1
            st_a[top], st_b[top], st_lb[top] = fa, fb, far
            st_off[top, :] = off
            st_off[top, j] = max(abs(diff), old)
            top += 1
            st_a[top], st_b[top], st_lb[top] = na, nb, lb
            st_off[top, :] = off
    if radius < 0:
        return best_i, best_d
    res = np.array(found, dtype=np.int64)
    res.sort()
    return res, np.empty(0)


@njit(**_JIT)
def knn(points, perm, sdim, blocks, n_blocks, tail, n, q, k, w, norm):
    """The k rows of least distance to q (D,), sorted by distance then index.

    Args:
        points: (N, D) rows; perm, sdim: the blocks' trees; blocks: (B, 2) row ranges, the
            first n_blocks used; tail: first row of the linear tail; n: rows in all.
        q: (D,) the query.
        k: how many (all rows where n < k).
        w: (D,) weights; norm: 0 the plain Euclidean chord, 1 weighted L1, 2 weighted L2.

    Returns:
        indices (k,), distances (k,).
    """
    return _search(points, perm, sdim, blocks, n_blocks, tail, n, q, k, -1.0, w, norm)


@njit(**_JIT)
def within(points, perm, sdim, blocks, n_blocks, tail, n, q, radius, w, norm):
    """Indices (ascending) of all rows within ``radius`` >= 0 of q (D,) (distance <= radius).

    Arguments as :func:`knn`.
    """
    return _search(points, perm, sdim, blocks, n_blocks, tail, n, q, 1, radius, w, norm)[0]
