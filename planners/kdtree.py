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
def build(points, perm, sdim, bmin, bmax, lo, hi):
    """Build the block over rows [lo, hi) of points (N, D) into perm, sdim, and each node's
    bounding box of its rows into bmin, bmax (N, D), all at the node's key ``(a + b) // 2``."""
    for i in range(lo, hi):
        perm[i] = i
    stack = [(lo, hi)]
    dim = points.shape[1]
    while len(stack) > 0:
        a, b = stack.pop()
        key = (a + b) // 2
        best_j, best_spread = 0, -1.0
        for j in range(dim):
            mn, mx = np.inf, -np.inf
            for r in range(a, b):
                v = points[perm[r], j]
                mn = min(mn, v)
                mx = max(mx, v)
            bmin[key, j] = mn
            bmax[key, j] = mx
            if mx - mn > best_spread:
                best_spread, best_j = mx - mn, j
        if b - a <= LEAF:
            continue
        vals = np.empty(b - a)
        for r in range(a, b):
            vals[r - a] = points[perm[r], best_j]
        order = np.argsort(vals, kind="mergesort")
        seg = perm[a:b].copy()
        for r in range(b - a):
            perm[a + r] = seg[order[r]]
        sdim[key] = best_j
        stack.append((a, key))
        stack.append((key + 1, b))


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
def _box(q, bmin, bmax, key, w, norm):
    """The lower bound of the distance of q (D,) from a node's rows by its bounding box, in
    the compared power (squared for norm 0 and 2). Rounding is monotone, so it never exceeds
    a row's computed distance (summed in the same order)."""
    acc = 0.0
    for j in range(q.shape[0]):
        u = bmin[key, j] - q[j]
        v = q[j] - bmax[key, j]
        g = u if u > v else v
        if g > 0.0:
            if norm == 0:
                acc += g * g
            elif norm == 1:
                acc += g * w[j]
            else:
                g = g * w[j]
                acc += g * g
    return acc


@njit(**_JIT)
def _search(points, perm, sdim, bmin, bmax, blocks, n_blocks, tail, n, q, k, radius, w, norm):
    """Both queries: the k nearest (radius < 0) or all within radius (k ignored)."""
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
    lim = np.inf
    if radius >= 0:
        lim = (radius if norm == 1 else radius * radius) * (1.0 + PRUNE_RTOL)
    for bi in range(n_blocks):
        a0, b0 = blocks[bi, 0], blocks[bi, 1]
        top = 0
        st_a[0], st_b[0], st_lb[0] = a0, b0, _box(q, bmin, bmax, (a0 + b0) // 2, w, norm)
        while top >= 0:
            a, b, lb = st_a[top], st_b[top], st_lb[top]
            top -= 1
            if radius < 0 and count == kk:
                kth = best_d[kk - 1]
                lim = (kth if norm == 1 else kth * kth) * (1.0 + PRUNE_RTOL)
            if lb > lim:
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
            l1 = _box(q, bmin, bmax, (a + mid) // 2, w, norm)
            l2 = _box(q, bmin, bmax, (mid + 1 + b) // 2, w, norm)
            if l1 <= l2:  # the nearer child is popped first
                fa, fb, fl, na, nb, nl = mid + 1, b, l2, a, mid, l1
            else:
                fa, fb, fl, na, nb, nl = a, mid, l1, mid + 1, b, l2
            top += 1
            st_a[top], st_b[top], st_lb[top] = fa, fb, fl
            top += 1
            st_a[top], st_b[top], st_lb[top] = na, nb, nl
    if radius < 0:
        return best_i, best_d
    res = np.array(found, dtype=np.int64)
    res.sort()
    return res, np.empty(0)


@njit(**_JIT)
def knn(points, perm, sdim, bmin, bmax, blocks, n_blocks, tail, n, q, k, w, norm):
    """The k rows of least distance to q (D,), sorted by distance then index.

    Args:
        points: (N, D) rows; perm, sdim, bmin, bmax: the blocks' trees; blocks: (B, 2) row
            ranges, the first n_blocks used; tail: first row of the linear tail; n: rows in all.
        q: (D,) the query.
        k: how many (all rows where n < k).
        w: (D,) weights; norm: 0 the plain Euclidean chord, 1 weighted L1, 2 weighted L2.

    Returns:
        indices (k,), distances (k,).
    """
    return _search(points, perm, sdim, bmin, bmax, blocks, n_blocks, tail, n, q, k, -1.0, w, norm)


@njit(**_JIT)
def within(points, perm, sdim, bmin, bmax, blocks, n_blocks, tail, n, q, radius, w, norm):
    """Indices (ascending) of all rows within ``radius`` >= 0 of q (D,) (distance <= radius).

    Arguments as :func:`knn`.
    """
    args = (points, perm, sdim, bmin, bmax, blocks, n_blocks, tail, n)
    return _search(*args, q, 1, radius, w, norm)[0]


@njit(**_JIT)
def scan_within(points, n, q, w, norm, rtol):
    """Indices (ascending) of the rows of points[:n] within ``(1 + rtol)`` of the least
    weighted distance to q (D,) (norm 1 or 2), by one pass that stops summing a row once it
    exceeds the bound so far; and that least distance."""
    lo = np.inf
    dim = q.shape[0]
    out = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    m = 0
    for i in range(n):
        lim = lo * (1.0 + rtol) + 1e-300
        lim_p = lim if norm == 1 else lim * lim * (1.0 + PRUNE_RTOL)
        acc = 0.0
        over = False
        for j in range(dim):
            u = abs(q[j] - points[i, j]) * w[j]
            acc += u if norm == 1 else u * u
            if acc > lim_p:
                over = True
                break
        if over:
            continue
        d = acc if norm == 1 else math.sqrt(acc)
        if d < lo:
            lo = d
        out[m] = i
        dist[m] = d
        m += 1
    lim = lo * (1.0 + rtol) + 1e-300
    k = 0
    for r in range(m):
        if dist[r] <= lim:
            out[k] = out[r]
            k += 1
    return out[:k].copy(), lo
