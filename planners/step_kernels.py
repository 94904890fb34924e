"""Numba kernels of the tree planners' per-step arithmetic on (D,) float64 points: a straight
step, the checks of a step before its evaluation, and the weighted distance of two points as a
cheap screen.

One compiled call costs about a microsecond where the NumPy expressions they replace cost
several (each ufunc call has its own overhead on a 10-element vector). Strict IEEE arithmetic
(no fastmath), compiled code cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

OK, DEGENERATE, OUTSIDE = 0, 1, 2
"""The verdicts of :func:`classify`."""

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def classify(q_new, q_near, lower, upper, tiny):
    """``DEGENERATE`` where no coordinate of q_new (D,) differs from q_near (D,) by more than
    ``tiny`` (a NaN difference counts as more), else ``OUTSIDE`` where a coordinate lies below
    lower (D,) or above upper (D,) (a NaN coordinate does not), else ``OK``: the NumPy tests
    ``np.abs(q_new - q_near).max() <= tiny`` and ``((q_new < lower) | (q_new > upper)).any()``."""
    largest = 0.0
    for j in range(q_new.shape[0]):
        d = abs(q_new[j] - q_near[j])
        if d > largest:
            largest = d
        elif d != d:  # a NaN is the largest, as in np.max
            largest = d
            break
    if largest <= tiny:
        return DEGENERATE
    for j in range(q_new.shape[0]):
        if q_new[j] < lower[j] or q_new[j] > upper[j]:
            return OUTSIDE
    return OK


@njit(**_JIT)
def weighted_distance(a, b, w, norm):
    """``sum_j |a_j - b_j| w_j`` (norm 1) or its Euclidean counterpart (norm 2) of (D,) points,
    summed in coordinate order: within a relative ``(D + 5) * 2**-53`` of the exact value."""
    acc = 0.0
    for j in range(a.shape[0]):
        u = abs(a[j] - b[j]) * w[j]
        acc += u if norm == 1 else u * u
    return acc if norm == 1 else math.sqrt(acc)


@njit(**_JIT)
def toward(a, b, s):
    """``a + s * (b - a)`` for (D,) points: elementwise the same three correctly rounded IEEE
    operations as NumPy's expression (no fused multiply-add), so bit-equal to it."""
    out = np.empty(a.shape[0])
    for j in range(a.shape[0]):
        out[j] = a[j] + s * (b[j] - a[j])
    return out


@njit(**_JIT)
def steer_and_check(nodes, i, target, distance, dx, lower, upper, tiny):
    """The straight step of :meth:`VectorSpace.steer` from nodes[i] (nodes (N, D)) toward
    target (D,) at ``distance`` (the target itself within dx, else :func:`toward` by
    ``dx / distance``), and its :func:`classify` verdict: (q_new (D,), verdict)."""
    a = nodes[i]
    if distance <= dx:
        q_new = target.copy()
    else:
        q_new = toward(a, target, dx / distance)
    return q_new, classify(q_new, a, lower, upper, tiny)


@njit(**_JIT)
def box_point(lower, u, span):
    """``lower + u * span`` for (D,) arrays, written into u and returned: elementwise the same
    two correctly rounded IEEE operations as NumPy's expression."""
    for j in range(u.shape[0]):
        u[j] = lower[j] + u[j] * span[j]
    return u
