"""torch's Euclidean norm of a float64 vector, computed inline by compiled code, bit for bit.

:class:`~planners.VectorSpace` defines its ``norm=2`` distances by the torch reduction
``torch.linalg.vector_norm(diff, 2, -1)``, so that trees stay those of the all-torch cRRT. One
such call costs a few microseconds of dispatch, more than the rest of a compiled nearest-vertex
search on a small tree. Its CPU kernel for a contiguous last dimension sums the squares in
``L`` lanes (``L`` doubles per vector: 4 in the ``DEFAULT`` and ``AVX2`` builds, 8 in
``AVX512``), the lanes of each full vector in order, adds the lanes in order, then the squares
of the remaining ``D mod L`` elements one by one, and takes the square root. Builds for CPUs
with FMA fuse that tail's multiply-add.

:func:`matching_form` checks, not assumes, which of these forms the running torch computes, for
one dimension D: it compares each form with torch on a fixed sample of vectors (magnitudes from
1e-160 to 1e150, so that squares underflow and the lanes' order shows in the last bit), and
returns a form only where it matched every one. Where none matched (another torch, another
kernel), callers keep calling torch.

Strict IEEE arithmetic (no fastmath), compiled code cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from numba import njit

from torchmanifold.compiled._exp import fma

NONE = -1
"""No form matched: call torch."""
FORMS = ((4, False), (4, True), (8, False), (8, True))
"""Form k: (lanes, fused tail) of the torch kernel it mirrors."""

_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def norm2(x, form):
    """torch's ``vector_norm(x, 2)`` of x (D,) float64 in ``form`` (an index into FORMS)."""
    lanes = 8 if form >= 2 else 4
    fused = form % 2 == 1
    n = x.shape[0]
    full = n - n % lanes
    acc = np.zeros(8)
    for d in range(0, full, lanes):
        for k in range(lanes):
            v = x[d + k]
            acc[k] = acc[k] + v * v
    s = acc[0]
    for k in range(1, lanes):
        s = s + acc[k]
    for d in range(full, n):
        v = x[d]
        s = fma(v, v, s) if fused else s + v * v
    return math.sqrt(s)


@njit(**_JIT)
def _norm2_rows(rows, form, out):
    for i in range(rows.shape[0]):
        out[i] = norm2(rows[i], form)


def _sample(dim: int) -> np.ndarray:
    """(S, D) nonnegative test vectors: random magnitudes over 310 decades, and rows of one
    scale each (where the lanes' summation order shows most)."""
    rng = np.random.default_rng(20261217)
    spread = np.abs(rng.standard_normal((192, dim))) * 10.0 ** rng.uniform(-160, 150, (192, 1))
    mixed = np.abs(rng.standard_normal((192, dim))) * 10.0 ** rng.uniform(-3, 3, (192, dim))
    plain = rng.uniform(0.0, 1.0, (128, dim))
    return np.concatenate([spread, mixed, plain, np.zeros((1, dim))])


def matching_form(dim: int) -> int:
    """The form (index into FORMS) that equals torch's ``vector_norm(·, 2, -1)`` on every
    vector of a fixed sample of dimension ``dim``, or NONE."""
    if dim < 1:
        return NONE
    rows = _sample(dim)
    want = torch.linalg.vector_norm(torch.from_numpy(rows), 2, -1).numpy()
    got = np.empty(len(rows))
    for form in range(len(FORMS)):
        _norm2_rows(rows, form, got)
        if np.array_equal(got.view(np.uint64), want.view(np.uint64)):
            return form
    return NONE
