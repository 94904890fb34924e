"""Numba kernels of one LSML query: basis, projection, snake, nearest node and walk (float64).

Strict IEEE arithmetic (no fastmath), ``cache=True``: the compiled code is cached on disk, in
``NUMBA_CACHE_DIR`` when set, else next to this file, else (read-only installs) in Numba's
user-wide cache directory. Each function mirrors a kernel of :mod:`torchmanifold.kernels` and
the loops of :class:`~torchmanifold.Projection` and :class:`~torchmanifold.Snake` for one point.

Model arrays, passed to every kernel:
    w: (F, D d) ``scale * theta`` reshaped and transposed (zero columns may follow, up to
    :data:`ROW_BLOCK`); centres: (D, K), transposed; csq: (K,)
    squared centre norms;
    offset: (D,); scale, sigma2: floats; const: 1 with the constant feature; d: manifold dim;
    eps: the rank tolerance; fexp: the form of exp (:mod:`._exp`: LIBM calls the C library,
    FUSED and PLAIN take it inline, equal to the C library's where ``_exp.matching_form()``
    returned that form).

The public kernels allocate their scratch arrays once per call and hand them to the ``_into``
kernels, which write their results into arrays they are given: a snake evaluates the basis a
thousand times, and allocating its five small arrays each time cost a sixth of a query. The
arithmetic, and so every result, is the same either way.

A snake's relaxation sweeps run batched over its interior points (:mod:`._relax`), bit for bit
the per-point sweep :func:`_relax_points_into`, which stays as the reference.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._exp import exp_into
from ._relax import _relax_into, relax_workspace

_TINY = float(np.finfo(np.float64).tiny)
ROW_BLOCK = 8
"""``w`` may have zero columns appended up to a multiple of this: H(x)'s sum then vectorises
without a scalar remainder (its D d real rows are computed as without them)."""
_LOSES_RTOL = 1e-9  # far above the rounding of a snake's length and of a chord (1e-14)
_JIT = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_JIT)
def basis_workspace(dim, d, k, f):
    """Scratch arrays of one basis evaluation: xn (D,), dot (K,), phi (F,), hf (D d rounded up
    to a multiple of ROW_BLOCK,), q (D, d)."""
    rows = -(-(dim * d) // ROW_BLOCK) * ROW_BLOCK
    return np.empty(dim), np.empty(k), np.empty(f), np.empty(rows), np.empty((dim, d))


@njit(**_JIT)
def _basis_into(x, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, ws):
    """Orthonormal tangent basis at one point x (D,): Gram-Schmidt of H(x), written to ws[4]
    (D, d) and returned; ws from :func:`basis_workspace`.

    ``w`` is (F, D d) and ``centres`` (D, K), both transposed, so that the inner loops run over
    independent outputs and vectorise; every sum still runs in index order, in strict float.
    """
    xn, dot, phi, hf, q = ws
    dim = x.shape[0]
    k = centres.shape[1]
    f = w.shape[0]
    xsq = 0.0
    for j in range(dim):
        xn[j] = (x[j] - offset[j]) / scale
        xsq += xn[j] * xn[j]
    # dot[i] = sum_j xn[j] centres[j, i] in index order from 0.0, four terms per pass
    dot[:] = 0.0
    j = 0
    while j + 4 <= dim:
        x0, x1, x2, x3 = xn[j], xn[j + 1], xn[j + 2], xn[j + 3]
        for i in range(k):
            dot[i] = (
                ((dot[i] + x0 * centres[j, i]) + x1 * centres[j + 1, i]) + x2 * centres[j + 2, i]
            ) + x3 * centres[j + 3, i]
        j += 4
    while j < dim:
        for i in range(k):
            dot[i] += xn[j] * centres[j, i]
        j += 1
    den = -2.0 * sigma2
    for i in range(k):  # the exps' arguments, in place of the dots
        d2 = (csq[i] + -2.0 * dot[i]) + xsq
        if d2 < 0.0:
            d2 = 0.0
        dot[i] = d2 / den
    exp_into(dot[:k], phi, fexp)
    if const:
        phi[k] = 1.0
    # hf[row] = sum_i phi[i] w[i, row], summed in index order from 0.0; four terms per pass
    # over hf (each added in turn, as one term per pass adds them) halve its loads and stores
    hf[:] = 0.0
    rows = w.shape[1]  # D d, or more where w has zero columns appended (ROW_BLOCK)
    i = 0
    while i + 4 <= f:
        p0, p1, p2, p3 = phi[i], phi[i + 1], phi[i + 2], phi[i + 3]
        for row in range(rows):
            hf[row] = (
                ((hf[row] + p0 * w[i, row]) + p1 * w[i + 1, row]) + p2 * w[i + 2, row]
            ) + p3 * w[i + 3, row]
        i += 4
    while i < f:
        for row in range(rows):
            hf[row] += phi[i] * w[i, row]
        i += 1
    for c in range(d):
        hn = 0.0
        for r in range(dim):
            q[r, c] = hf[r * d + c]
            hn += q[r, c] * q[r, c]
        hn = math.sqrt(hn)
        for p in range(c):
            proj = 0.0
            for r in range(dim):
                proj += q[r, p] * q[r, c]
            for r in range(dim):
                q[r, c] -= proj * q[r, p]
        nv = 0.0
        for r in range(dim):
            nv += q[r, c] * q[r, c]
        nv = math.sqrt(nv)
        if nv > eps * hn:
            for r in range(dim):
                q[r, c] /= nv
        else:
            for r in range(dim):
                q[r, c] = 0.0
    return q


@njit(**_JIT)
def basis(x, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp):
    """Orthonormal tangent basis (D, d) at one point x (D,), in a new array."""
    ws = basis_workspace(x.shape[0], d, centres.shape[1], w.shape[0])
    return _basis_into(x, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, ws).copy()


@njit(**_JIT)
def nearest_row(x, rows):
    """Index of the row of rows (M, D) nearest to x (D,); the first on ties."""
    best = 0
    best_d = np.inf
    for i in range(rows.shape[0]):
        s = 0.0
        for j in range(x.shape[0]):
            t = x[j] - rows[i, j]
            s += t * t
        if s < best_d:
            best_d = s
            best = i
    return best


@njit(**_JIT)
def _nearest_column(x, cols, dist):
    """:func:`nearest_row` of x (D,) among the columns of cols (D, M), in its arithmetic (each
    squared distance summed over j in order from 0.0; the first least on ties; NaN never
    least), with the M sums running side by side; dist (M,) is scratch."""
    dist[:] = 0.0
    for j in range(x.shape[0]):
        xj = x[j]
        for i in range(cols.shape[1]):
            t = xj - cols[j, i]
            dist[i] += t * t
    best = 0
    best_d = np.inf
    for i in range(dist.shape[0]):
        if dist[i] < best_d:
            best_d = dist[i]
            best = i
    return best


@njit(**_JIT)
def nearest_column(x, cols):
    """Index of the column of cols (D, M) nearest to x (D,): :func:`nearest_row` of x among
    the rows of cols.T, equal to it, faster."""
    return _nearest_column(x, cols, np.empty(cols.shape[1]))


@njit(**_JIT)
def _norm(v):
    s = 0.0
    for j in range(v.shape[0]):
        s += v[j] * v[j]
    return math.sqrt(s)


@njit(**_JIT)
def _coordinates(q, v, coef):
    """Tangent coordinates coef (d,) = Q^T v of v (D,) in the basis q (D, d)."""
    for c in range(q.shape[1]):
        acc = 0.0
        for j in range(q.shape[0]):
            acc += q[j, c] * v[j]
        coef[c] = acc


@njit(**_JIT)
def _lift(q, coef, alpha, step):
    """The ambient step (D,) = alpha Q coef of tangent coordinates coef (d,)."""
    for j in range(q.shape[0]):
        acc = 0.0
        for c in range(q.shape[1]):
            acc += q[j, c] * coef[c]
        step[j] = alpha * acc


@njit(**_JIT)
def project_workspace(dim, d, k, f):
    """Scratch arrays of one projection: the basis's, then diff (D,), coef (d,), step (D,)."""
    return basis_workspace(dim, d, k, f), (np.empty(dim), np.empty(d), np.empty(dim))


@njit(**_JIT)
def _project_into(
    x, start, cur, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, pcfg, pws
):
    """Projection of x (D,) from start (D,) into cur (D,); pcfg = (step_size, cap, atol, rtol,
    max_iter); pws from :func:`project_workspace`.

    Returns:
        converged, iterations.
    """
    step_size, cap, atol, rtol = pcfg[0], pcfg[1], pcfg[2], pcfg[3]
    max_iter = int(pcfg[4])
    ws, (diff, coef, step) = pws
    dim = x.shape[0]
    cur[:] = start
    residual = np.inf
    alpha = step_size
    iters = 0
    for _ in range(max_iter + 1):
        q = _basis_into(cur, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, ws)
        for j in range(dim):
            diff[j] = x[j] - cur[j]
        _coordinates(q, diff, coef)
        res = _norm(coef)
        if res > residual:
            alpha = 0.5 * alpha
        else:
            alpha = min(1.5 * alpha, step_size)
        residual = res
        if not (res > atol + rtol * _norm(diff) and iters < max_iter):
            break
        _lift(q, coef, alpha, step)
        fac = cap / max(_norm(step), cap)
        for j in range(dim):
            cur[j] = cur[j] + step[j] * fac
        iters += 1
    for j in range(dim):
        diff[j] = x[j] - cur[j]
    converged = residual <= atol + rtol * _norm(diff)
    return converged, iters


@njit(**_JIT)
def project(x, start, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, pcfg):
    """Projection of x (D,) from start (D,); pcfg = (step_size, cap, atol, rtol, max_iter).

    Returns:
        point (D,), converged, iterations.
    """
    pws = project_workspace(x.shape[0], d, centres.shape[1], w.shape[0])
    cur = np.empty(x.shape[0])
    ok, iters = _project_into(
        x, start, cur, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, pcfg, pws
    )
    return cur, ok, iters


@njit(**_JIT)
def _polyline(path):
    total = 0.0
    for t in range(path.shape[0] - 1):
        s = 0.0
        for j in range(path.shape[1]):
            u = path[t + 1, j] - path[t, j]
            s += u * u
        total += math.sqrt(s)
    return total


@njit(**_JIT)
def snake_workspace(t_pts, dim, d, k, f, m):
    """Scratch arrays of one snake: the projection's, then p (D,), g (T, D), the distances
    (M,) to the M anchors and each point's last projection basis (T, D, d), then the batched
    relaxation's (:func:`._relax.relax_workspace`)."""
    scratch = (np.empty(dim), np.empty((t_pts, dim)), np.empty(m), np.empty((t_pts, dim, d)))
    return project_workspace(dim, d, k, f), scratch, relax_workspace(t_pts, dim, d, k, f)


@njit(**_JIT)
def _relax_points_into(
    path, last, w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, scfg, g, pws
):
    """The relaxation of :func:`._relax._relax_into`, one interior point after another: the
    reference the batched one equals bit for bit (the tests compare them). path (T, D) is
    relaxed in place; last (T, D, d) as there; g (T, D) and pws are scratch.

    Returns:
        length, iterations.
    """
    ws, (_, coef, step) = pws
    t_pts, dim = path.shape
    step_size, cap, rtol = scfg[0], scfg[1], scfg[2]
    n_iter = int(scfg[3])
    length = _polyline(path)
    iters = 0
    for _ in range(n_iter):
        for t in range(1, t_pts - 1):
            for j in range(dim):
                g[t, j] = 2.0 * path[t, j] - path[t - 1, j] - path[t + 1, j]
        for t in range(1, t_pts - 1):
            if iters == 0:  # path[t] is still the projected point
                q = last[t]
            else:
                q = _basis_into(
                    path[t], w, centres, csq, offset, scale, sigma2, const, d, eps, fexp, ws
                )
            _coordinates(q, g[t], coef)
            _lift(q, coef, step_size, step)
            fac = cap / max(_norm(step), cap)
            for j in range(dim):
                path[t, j] = path[t, j] - step[j] * fac
        new = _polyline(path)
        change = abs(length - new) / max(new, _TINY)
        length = new
        iters += 1
        if change < rtol:
            break
    return length, iters


@njit(**_JIT)
def _snake_into(
    a,
    b,
    s,
    anchors,
    anchor_cols,
    w,
    centres,
    csq,
    offset,
    scale,
    sigma2,
    const,
    d,
    eps,
    fexp,
    pcfg,
    scfg,
    path,
    sws,
    pointwise=False,
):
    """Relaxed snake from a (D,) to b (D,) through T = len(s) points at chord fractions s (T,),
    written to path (T, D); scfg = (step_size, cap, rtol, n_iter); sws from
    :func:`snake_workspace`. The relaxation runs batched (:func:`._relax._relax_into`), or
    with ``pointwise`` one point after another (:func:`_relax_points_into`), bit for bit the
    same.

    Returns:
        length, iterations.
    """
    pws, (p, g, dist, last), rws = sws
    ws = pws[0]
    t_pts = s.shape[0]
    dim = a.shape[0]
    for t in range(t_pts):
        for j in range(dim):
            path[t, j] = a[j] + s[t] * (b[j] - a[j])
    if t_pts <= 2:
        return _polyline(path), 0
    for t in range(1, t_pts - 1):
        p[:] = path[t]
        end = a if s[t] <= 0.5 else b
        anc = anchors[_nearest_column(p, anchor_cols, dist)]
        de = 0.0
        da = 0.0
        for j in range(dim):
            de += (p[j] - end[j]) ** 2
            da += (p[j] - anc[j]) ** 2
        start = end if math.sqrt(de) <= math.sqrt(da) else anc
        _project_into(
            p,
            start,
            path[t],
            w,
            centres,
            csq,
            offset,
            scale,
            sigma2,
            const,
            d,
            eps,
            fexp,
            pcfg,
            pws,
        )
        last[t] = ws[4]  # the basis at the projected point: the first relaxation's, reused
    model = (w, centres, csq, offset, scale, sigma2, const, d, eps, fexp)
    if pointwise:
        return _relax_points_into(path, last, *model, scfg, g, pws)
    return _relax_into(path, last, *model, scfg, rws)


@njit(**_JIT)
def snake(
    a,
    b,
    s,
    anchors,
    anchor_cols,
    w,
    centres,
    csq,
    offset,
    scale,
    sigma2,
    const,
    d,
    eps,
    fexp,
    pcfg,
    scfg,
    pointwise=False,
):
    """Relaxed snake from a (D,) to b (D,) through T = len(s) points at chord fractions s (T,);
    scfg = (step_size, cap, rtol, n_iter); ``pointwise`` relaxes with the per-point reference
    loop (the same result, slower).

    Returns:
        path (T, D), length, iterations.
    """
    dim = a.shape[0]
    sws = snake_workspace(s.shape[0], dim, d, centres.shape[1], w.shape[0], anchors.shape[0])
    path = np.empty((s.shape[0], dim))
    model = (w, centres, csq, offset, scale, sigma2, const, d, eps, fexp)
    length, iters = _snake_into(
        a, b, s, anchors, anchor_cols, *model, pcfg, scfg, path, sws, pointwise
    )
    return path, length, iters


@njit(**_JIT)
def nearest(
    query,
    nodes,
    n_cand,
    s,
    anchors,
    anchor_cols,
    w,
    centres,
    csq,
    offset,
    scale,
    sigma2,
    const,
    d,
    eps,
    fexp,
    pcfg,
    scfg,
):
    """Geodesically nearest of nodes (M, D) to query (D,) among its n_cand chord-nearest.

    Returns:
        index, geodesic length, path (T, D) from the node to the query, snakes relaxed.
    """
    m, dim = nodes.shape
    c = m if n_cand <= 0 or n_cand >= m else n_cand
    chord = np.empty(m)
    for i in range(m):
        acc = 0.0
        for j in range(dim):
            u = query[j] - nodes[i, j]
            acc += u * u
        chord[i] = math.sqrt(acc)
    order = np.argsort(chord, kind="mergesort")[:c]
    sws = snake_workspace(s.shape[0], dim, d, centres.shape[1], w.shape[0], anchors.shape[0])
    best_path = np.empty((s.shape[0], dim))
    path = np.empty((s.shape[0], dim))
    model = (w, centres, csq, offset, scale, sigma2, const, d, eps, fexp)
    best = order[0]
    best_len, _ = _snake_into(
        nodes[best], query, s, anchors, anchor_cols, *model, pcfg, scfg, best_path, sws
    )
    n_snakes = 1
    bound = best_len  # candidates are pruned against the first snake, as the batched path does
    qmax = 0.0
    for j in range(dim):
        qmax = max(qmax, abs(query[j]))
    for r in range(1, c):
        i = order[r]
        if not chord[i] < bound:
            continue
        # nor relaxed where it could not win: a snake is a polyline from the node to the query
        # (its last point a + (b - a) within an ulp of b per coordinate), never shorter than
        # their chord but for rounding (a relative 1e-14 in the two sums, 1e-15 of the
        # coordinates in that end), so a chord clearly above the best length loses
        if chord[i] - best_len > _LOSES_RTOL * (best_len + qmax + chord[i]):
            continue
        length, _ = _snake_into(
            nodes[i], query, s, anchors, anchor_cols, *model, pcfg, scfg, path, sws
        )
        n_snakes += 1
        if length < best_len:
            best, best_len = i, length
            best_path, path = path, best_path
    return best, best_len, best_path, n_snakes


@njit(**_JIT)
def walk(path, dx):
    """Point (D,) at arc length dx along path (T, D); the end point where the path is shorter."""
    t_pts = path.shape[0]
    if t_pts == 1:
        return path[0].copy()
    seg = np.empty(t_pts - 1)
    cum = np.empty(t_pts)
    cum[0] = 0.0
    for t in range(t_pts - 1):
        acc = 0.0
        for j in range(path.shape[1]):
            u = path[t + 1, j] - path[t, j]
            acc += u * u
        seg[t] = math.sqrt(acc)
        cum[t + 1] = cum[t] + seg[t]
    length = cum[t_pts - 1]
    if length <= dx:
        return path[t_pts - 1].copy()
    travelled = length if length < dx else dx
    k = np.searchsorted(cum, travelled) - 1  # side="left", as torch.searchsorted
    k = min(max(k, 0), t_pts - 2)
    frac = (travelled - cum[k]) / max(seg[k], _TINY)
    frac = min(max(frac, 0.0), 1.0)
    out = np.empty(path.shape[1])
    for j in range(path.shape[1]):
        out[j] = path[k, j] + frac * (path[k + 1, j] - path[k, j])
    return out
