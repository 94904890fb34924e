"""Numba kernels of a snake's relaxation with its interior points side by side (float64).

A snake's relaxation moves every interior point t by a step computed from its own tangent
basis at its own point and its own force g[t] only (all g first, then all steps: a Jacobi
sweep), so the T - 2 updates of one sweep are independent. Here they run as one batch, the
points on the innermost, contiguous axis: the per-point chains of :mod:`._numba` (the sums over
D of Gram-Schmidt, coordinates, lift and norm, their square roots and divisions) then vectorise
across points instead of running one after another.

Every per-point value is computed by the same IEEE operations in the same order as
:func:`._numba._basis_into`, ``_coordinates``, ``_lift`` and ``_norm`` compute it (each sum from
0.0 in index order, the same grouping, the same exp), in strict float (no fastmath), so the
batch returns the per-point relaxation's path and length bit for bit.

Arrays of a batch, N = the T - 2 interior points padded up to a multiple of :data:`LANES` (the
padding points copy the last interior point and never move):
    x: (D, N) points; q: (D d, N) their bases, q[r d + c] the row r of column c.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._exp import exp_into

_TINY = float(np.finfo(np.float64).tiny)
LANES = 4
"""Interior points are padded up to a multiple of this (a vector of float64 on AVX2), so the
loops over points run without a scalar remainder."""
_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def relax_workspace(t_pts, dim, d, k, f):
    """Scratch arrays of a batched relaxation of a T-point snake (N = T - 2 padded to LANES):
    x, g, xn, step (D, N); dot (K, N); phi (F, N); q (D d, N); xsq, hn, nv, fac (N,);
    coef (d, N); seg (N + 1,)."""
    n = max(t_pts - 2, 1)
    n = -(-n // LANES) * LANES
    mats = (np.empty((dim, n)), np.empty((dim, n)), np.empty((dim, n)), np.empty((dim, n)))
    feats = (np.empty((k, n)), np.empty((f, n)), np.empty((dim * d, n)))
    vecs = (np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty((d, n)))
    return mats, feats, vecs, np.empty(n + 1)


@njit(**_JIT)
def _bases_into(x, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, rws):
    """Orthonormal tangent bases at the N points x (D, N), written to rws's q (D d, N): per
    point, :func:`._numba._basis_into`'s arithmetic in its order."""
    (_, _, xn, _), (dot, phi, q), (xsq, hn, nv, _, _), _ = rws
    dim, n = x.shape
    k = centres.shape[1]
    f = w.shape[0]
    xsq[:] = 0.0
    for j in range(dim):
        xj, xnj, oj = x[j], xn[j], offset[j]
        for t in range(n):
            xnj[t] = (xj[t] - oj) / scale
            xsq[t] += xnj[t] * xnj[t]
    # dot[i] = sum_j xn[j] centres[j, i] in index order from 0.0, four terms per pass
    dot[:] = 0.0
    j = 0
    while j + 4 <= dim:
        x0, x1, x2, x3 = xn[j], xn[j + 1], xn[j + 2], xn[j + 3]
        for i in range(k):
            c0, c1, c2, c3 = centres[j, i], centres[j + 1, i], centres[j + 2, i], centres[j + 3, i]
            di = dot[i]
            for t in range(n):
                di[t] = (((di[t] + x0[t] * c0) + x1[t] * c1) + x2[t] * c2) + x3[t] * c3
        j += 4
    while j < dim:
        xj = xn[j]
        for i in range(k):
            cj = centres[j, i]
            di = dot[i]
            for t in range(n):
                di[t] += xj[t] * cj
        j += 1
    den = -2.0 * sigma2
    for i in range(k):  # the exps' arguments, in place of the dots
        di, ci = dot[i], csq[i]
        for t in range(n):
            d2 = (ci + -2.0 * di[t]) + xsq[t]
            if d2 < 0.0:
                d2 = 0.0
            di[t] = d2 / den
    exp_into(dot.reshape(k * n), phi.reshape(f * n)[: k * n], fexp)
    if const:
        phi[k] = 1.0
    # q[row] = sum_i phi[i] w[i, row] in index order from 0.0, four terms per pass; only the
    # D d real rows (w's zero columns are not needed here)
    rows = dim * d
    q[:] = 0.0
    i = 0
    while i + 4 <= f:
        p0, p1, p2, p3 = phi[i], phi[i + 1], phi[i + 2], phi[i + 3]
        for row in range(rows):
            w0, w1, w2, w3 = w[i, row], w[i + 1, row], w[i + 2, row], w[i + 3, row]
            qr = q[row]
            for t in range(n):
                qr[t] = (((qr[t] + p0[t] * w0) + p1[t] * w1) + p2[t] * w2) + p3[t] * w3
        i += 4
    while i < f:
        pi = phi[i]
        for row in range(rows):
            wi = w[i, row]
            qr = q[row]
            for t in range(n):
                qr[t] += pi[t] * wi
        i += 1
    # Gram-Schmidt of the columns, as _basis_into: hn, the projections out, nv, the scaling
    for c in range(d):
        hn[:] = 0.0
        for r in range(dim):
            qc = q[r * d + c]
            for t in range(n):
                hn[t] += qc[t] * qc[t]
        for t in range(n):
            hn[t] = math.sqrt(hn[t])
        for p in range(c):
            proj = nv  # scratch: the projection on column p
            proj[:] = 0.0
            for r in range(dim):
                qp, qc = q[r * d + p], q[r * d + c]
                for t in range(n):
                    proj[t] += qp[t] * qc[t]
            for r in range(dim):
                qp, qc = q[r * d + p], q[r * d + c]
                for t in range(n):
                    qc[t] -= proj[t] * qp[t]
        nv[:] = 0.0
        for r in range(dim):
            qc = q[r * d + c]
            for t in range(n):
                nv[t] += qc[t] * qc[t]
        for t in range(n):
            nv[t] = math.sqrt(nv[t])
            hn[t] = eps * hn[t]  # the rank threshold
        for r in range(dim):
            qc = q[r * d + c]
            for t in range(n):
                qc[t] = qc[t] / nv[t] if nv[t] > hn[t] else 0.0
    return q


@njit(**_JIT)
def _step_into(x, g, q, d, step_size, cap, rws):
    """x[:, t] -= fac step, step = step_size Q (Q^T g[:, t]) for each of the N points x (D, N)
    with forces g (D, N) and bases q (D d, N): per point, the arithmetic of ``_coordinates``,
    ``_lift``, ``_norm`` and the cap of :func:`._numba._snake_into`, in their order."""
    (_, _, _, step), _, (_, _, _, fac, coef), _ = rws
    dim, n = x.shape
    coef[:] = 0.0
    for c in range(d):
        cc = coef[c]
        for j in range(dim):
            qj, gj = q[j * d + c], g[j]
            for t in range(n):
                cc[t] += qj[t] * gj[t]
    fac[:] = 0.0  # the squared norm of the step, then its factor
    for j in range(dim):
        sj = step[j]
        sj[:] = 0.0
        for c in range(d):
            qj, cc = q[j * d + c], coef[c]
            for t in range(n):
                sj[t] += qj[t] * cc[t]
        for t in range(n):
            sj[t] = step_size * sj[t]
            fac[t] += sj[t] * sj[t]
    for t in range(n):
        fac[t] = cap / max(math.sqrt(fac[t]), cap)
    for j in range(dim):
        xj, sj = x[j], step[j]
        for t in range(n):
            xj[t] = xj[t] - sj[t] * fac[t]


@njit(**_JIT)
def _polyline_of(first, x, last, m, seg):
    """Length of the polyline first (D,), x[:, 0], ..., x[:, m - 1], last (D,), as
    :func:`._numba._polyline` sums it (each segment's squares in order from 0.0, the segments'
    lengths in path order); seg (m + 1,) is scratch."""
    dim = x.shape[0]
    seg[: m + 1] = 0.0
    for j in range(dim):
        xj = x[j]
        u = xj[0] - first[j]
        seg[0] += u * u
        for t in range(1, m):
            u = xj[t] - xj[t - 1]
            seg[t] += u * u
        u = last[j] - xj[m - 1]
        seg[m] += u * u
    total = 0.0
    for t in range(m + 1):
        total += math.sqrt(seg[t])
    return total


@njit(**_JIT)
def _relax_into(path, last, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, scfg, rws):
    """Relax the interior of the snake path (T, D), T >= 3, in place, as the per-point loop of
    :func:`._numba._relax_points_into` does, all interior points of a sweep in one batch; last
    (T, D, d) holds each interior point's basis at its current (projected) point, for the first
    sweep; scfg = (step_size, cap, rtol, n_iter); rws from :func:`relax_workspace`.

    Returns:
        length, iterations.
    """
    (x, g, _, _), (_, _, q), _, seg = rws
    t_pts, dim = path.shape
    m = t_pts - 2
    n = x.shape[1]
    first, end = path[0], path[t_pts - 1]
    for j in range(dim):
        xj = x[j]
        for t in range(m):
            xj[t] = path[t + 1, j]
        for t in range(m, n):
            xj[t] = path[m, j]  # padding: a copy of the last interior point
        for c in range(d):
            qr = q[j * d + c]
            for t in range(m):
                qr[t] = last[t + 1, j, c]
            for t in range(m, n):
                qr[t] = last[m, j, c]
    g[:] = 0.0  # the padding's force stays 0: its points never move
    step_size, cap, rtol = scfg[0], scfg[1], scfg[2]
    n_iter = int(scfg[3])
    length = _polyline_of(first, x, end, m, seg)
    iters = 0
    for _ in range(n_iter):
        for j in range(dim):
            xj, gj = x[j], g[j]
            if m == 1:
                gj[0] = 2.0 * xj[0] - first[j] - end[j]
                continue
            gj[0] = 2.0 * xj[0] - first[j] - xj[1]
            for t in range(1, m - 1):
                gj[t] = 2.0 * xj[t] - xj[t - 1] - xj[t + 1]
            gj[m - 1] = 2.0 * xj[m - 1] - xj[m - 2] - end[j]
        if iters > 0:  # at first the bases of the projected points are those in last
            _bases_into(x, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, rws)
        _step_into(x, g, q, d, step_size, cap, rws)
        new = _polyline_of(first, x, end, m, seg)
        change = abs(length - new) / max(new, _TINY)
        length = new
        iters += 1
        if change < rtol:
            break
    for t in range(m):
        for j in range(dim):
            path[t + 1, j] = x[j, t]
    return length, iters
