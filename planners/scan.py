"""Numba kernel of cRRT's linear nearest-vertex screen: every vertex's weighted distance in one
compiled pass over a transposed (D, N) copy of the vertices, and the rows that may be least.

Why transposed: summing each row's coordinates in order (the strict IEEE order, no fastmath)
is a chain of dependent additions; with the coordinates of many rows side by side the compiler
runs that chain for several rows at once (SIMD across rows), each row still summed in order.

Why this is only a screen: :class:`~planners.VectorSpace` defines its distances by a torch
reduction, whose summation order is torch's (and its CPU's) own. A computed sum of nonnegative
terms lies within a relative ``(D + 5) * 2**-53`` of the exact one in any order, so every row
whose torch distance is least lies within ``rtol`` (1e-9: far above that for any D below 1e6)
of the least screened distance. The caller settles those rows in torch.

Strict IEEE arithmetic (no fastmath), compiled code cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SLACK = 1e-140
"""Absolute slack of the screen's bound [distance units]: squared (1e-280) still far above
subnormal rounding (about 5e-324 per operation), where relative bounds fail."""
HUGE = 1e150
"""A least screened distance above this (squares near overflow), or a NaN anywhere, gives up
the screen: the caller settles every row."""

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def candidates(cols, n_copied, nodes, q, w, norm, rtol, acc, out, diff):
    """The rows of nodes that may be nearest to q under the weighted L1 (norm 1) or L2 (norm 2)
    metric.

    Args:
        cols: (D, C) the vertices' coordinates, vertex i in column i (C >= N); the first
            ``n_copied`` columns already hold rows of nodes, the others are copied here.
        n_copied: how many rows of nodes cols holds.
        nodes: (N, D) the vertices.
        q: (D,) the query.
        w: (D,) the positive weights.
        norm: 1 or 2.
        rtol: relative margin of the bound (see the module).
        acc: (C,) scratch.
        out: (C,) int64: the candidate rows, ascending, in ``out[:m]``.
        diff: (D,): ``|q - vertex| * w`` of the first candidate, elementwise (each element one
            correctly rounded IEEE operation, so bit-equal to NumPy's and torch's).

    Returns:
        m, the number of candidates (-1: a NaN, or a least distance above ``HUGE``: settle all).
    """
    n, dim = nodes.shape
    for i in range(n_copied, n):
        for j in range(dim):
            cols[j, i] = nodes[i, j]
    for i in range(n):
        acc[i] = 0.0
    for j in range(dim):
        qj, wj = q[j], w[j]
        c = cols[j]
        if norm == 1:
            for i in range(n):
                acc[i] += abs(c[i] - qj) * wj
        else:
            for i in range(n):
                u = (c[i] - qj) * wj
                acc[i] += u * u
    lo = np.inf
    for i in range(n):
        a = acc[i]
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
    m = 0
    for i in range(n):
        if acc[i] <= lim:
            out[m] = i
            m += 1
    first = out[0]
    for j in range(dim):
        diff[j] = abs(q[j] - cols[j, first]) * w[j]
    return m
