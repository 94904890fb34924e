"""Nearest-vertex indices of a growing tree: one contract, a linear reference and KD-trees.

The contract (:class:`NearestIndex`): ``nearest(query, nodes)`` answers exactly what the
space's own linear search ``space.nearest(query, nodes)`` answers (the same vertex, ties
included, the same distance and local path), for a vertex set ``nodes`` (N, D) that grows by
appending rows and never changes a row (a tree's vertex buffer). An index belongs to one
vertex set; a shorter set than the last one starts it afresh.

:class:`VectorScanIndex` (cRRT's default) screens every vertex in one compiled pass
(:mod:`planners.scan`) over its own float32 transposed copy of the vertices and settles the few
that may be least by the same torch reduction as :meth:`VectorSpace.nearest` (for ``norm=2``
computed inline, :mod:`planners.torch_norm`). From ``GROUP_FROM`` vertices on it screens spatial
groups of them nearest box first and skips the groups that cannot hold a candidate
(:mod:`planners.group_scan`): the same candidates, a fraction of the work.

The sublinear indices keep an incremental KD-tree (:mod:`planners.kdtree`) on the ambient
coordinates and use it as a candidate filter in front of the space's exact answer:

- :class:`VectorKDIndex` (cRRT): every vertex within rounding of the least weighted distance,
  settled by the same torch reduction as :meth:`VectorSpace.nearest`.
- :class:`ChordKDIndex` (mRRT, compiled path): the ``n_candidates`` chord-nearest vertices,
  ordered by chord then index exactly as the compiled kernel orders them, handed to the kernel,
  which prunes them by the first snake's length and relaxes the rest.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
import torch

if TYPE_CHECKING:
    from .space import CompiledLSMLSpace, Nearest, Space, VectorSpace

LINEAR_BELOW = 64
"""Vertex sets smaller than this are searched linearly (the scan is cheaper than the tree)."""


class NearestIndex(ABC):
    """The nearest vertex of a growing vertex set, as the space's linear search answers it."""

    @abstractmethod
    def nearest(self, query: np.ndarray, nodes: np.ndarray) -> Nearest:
        """The vertex of ``nodes`` (N, D) nearest to ``query`` (D,); see the module's contract."""


class LinearIndex(NearestIndex):
    """The reference: the space's own scan over every vertex."""

    def __init__(self, space: Space) -> None:
        self.space = space

    def nearest(self, query, nodes):
        return self.space.nearest(query, nodes)


class VectorScanIndex(NearestIndex):
    """cRRT's default index: the linear search of :meth:`VectorSpace.nearest`, compiled.

    Every vertex's weighted distance is screened in one pass (:func:`planners.scan.candidates`,
    no temporaries); the vertices within ``SETTLE_RTOL`` of the least screened distance (every
    vertex whose torch distance may be least) are settled by the space's torch reduction, the
    first of the least winning, as in the linear search. A NaN or an overflowing screen settles
    every vertex, as the linear search does. The index keeps a float32 transposed copy of the
    vertices, to which each call appends the rows appended since the last (a shorter set starts
    afresh). On trees of ``GROUP_FROM`` vertices or more, the screen runs over spatial groups of
    the vertices (:mod:`planners.group_scan`) with the same candidates.
    """

    SETTLE_RTOL = 1e-9
    GROUP_FROM = 2048
    """From this many vertices on, the screen visits spatial groups of them nearest box first
    (:mod:`planners.group_scan`), with the same answers; the groups are cut afresh whenever
    the rows appended since outnumber a sixteenth of the grouped ones."""

    def __init__(self, space: VectorSpace) -> None:
        from . import group_scan, scan  # Numba, imported where an index is made
        from .space import Nearest

        self.space = space
        self._nearest = Nearest
        self._scan = scan.nearest_one
        self._scan_grouped = group_scan.nearest_one_grouped
        self._build = group_scan.build
        self._form = space.norm_form  # torch's norm inline, where it matched torch's
        self._block = scan.BLOCK
        self._w = np.ascontiguousarray(space.weights, dtype=np.float64)
        self._norm = int(space.norm)
        dim = len(self._w)
        self._reset(dim, 256)
        self.nearest(np.zeros(dim), np.zeros((1, dim)))  # compile or load the kernels, untimed
        self._regroup(np.zeros((1, dim)))
        self.nearest(np.zeros(dim), np.zeros((1, dim)))
        self._reset(dim, 256)

    def _reset(self, dim: int, cap: int) -> None:
        self._cols = np.empty((dim, cap), dtype=np.float32)
        self._colmax = np.zeros(dim)
        self._acc = np.empty(cap)
        self._bmin = np.empty(cap // self._block + 1, dtype=np.float32)
        self._blk = np.empty(self._block, dtype=np.float32)
        self._out = np.empty(cap, dtype=np.int64)
        self._n = 0
        self._diff = np.empty(dim)
        self._diff_t = torch.from_numpy(self._diff)  # shares memory: the settle's input
        self._dist = np.empty(1)
        self._dist_t = torch.from_numpy(self._dist[0:1].reshape(()))  # and its output
        self._n_grouped = self._n_groups = 0

    def _regroup(self, nodes: np.ndarray) -> None:
        """Cut every row of ``nodes`` (N, D) into groups (:func:`planners.group_scan.build`)."""
        n, dim = nodes.shape
        cap = n // self._block + 2
        self._perm = np.empty(n, dtype=np.int64)
        self._starts = np.empty(cap, dtype=np.int64)
        self._gmin, self._gmax = np.empty((dim, cap)), np.empty((dim, cap))
        self._gcols = np.empty((cap, dim, self._block), dtype=np.float32)
        self._glb, self._gscreen = np.empty(cap), np.empty(cap, dtype=np.float32)
        self._n_groups = self._build(
            nodes, n, self._perm, self._starts, self._gmin, self._gmax, self._gcols
        )
        self._n_grouped = n

    def _make_room(self, n: int) -> None:
        """Start afresh for a shorter vertex set; grow the buffers to hold n rows."""
        dim = len(self._w)
        if n < self._n:
            self._reset(dim, max(256, n))
        if n > self._cols.shape[1]:
            cap = max(n, 2 * self._cols.shape[1])
            cols = np.empty((dim, cap), dtype=np.float32)
            cols[:, : self._n] = self._cols[:, : self._n]
            self._cols, self._acc = cols, np.empty(cap)
            self._out = np.empty(cap, dtype=np.int64)
            self._bmin = np.empty(cap // self._block + 1, dtype=np.float32)

    def nearest(self, query, nodes):
        n, w = len(nodes), self._w
        if (  # what the kernel does not take: the linear search answers (or raises)
            n == 0
            or nodes.dtype != np.float64
            or query.dtype != np.float64
            or nodes.shape[1:] != w.shape
            or query.shape != w.shape
        ):
            return self.space.nearest(query, nodes)
        if n > self._cols.shape[1] or n < self._n:
            self._make_room(n)
        if n >= self.GROUP_FROM and 16 * (n - self._n_grouped) > self._n_grouped:
            self._regroup(nodes)
        if self._n_groups:
            m = self._scan_grouped(
                self._cols, self._colmax, self._n, nodes, query, w, self._norm,
                self.SETTLE_RTOL, self._acc, self._out, self._diff, self._bmin, self._blk,
                self._gcols, self._perm, self._starts, self._n_groups, self._n_grouped,
                self._gmin, self._gmax, self._glb, self._gscreen, self._form, self._dist,
            )  # fmt: skip
        else:
            m = self._scan(
                self._cols, self._colmax, self._n, nodes, query, w, self._norm, self.SETTLE_RTOL,
                self._acc, self._out, self._diff, self._bmin, self._blk, self._form, self._dist,
            )  # fmt: skip
        self._n = n  # the kernel copied the rows appended since the last call
        if m == 1:  # the usual case: one vertex, its weighted difference already computed
            if self._form < 0:  # else the kernel computed torch's norm of it
                self.space.reduce(self._diff_t, out=self._dist_t)
            return self._nearest(int(self._out[0]), float(self._dist[0]))
        near = np.arange(n) if m < 0 else self._out[:m].copy()
        return self.space.settle(query, nodes, near)


class KDTree:
    """An incremental KD-tree over the rows of a growing vertex set (its own copy of them).

    Args:
        weights: (D,) metric weights (for ``norm`` 1 and 2); None for the plain chord.
        norm: 0 the Euclidean chord (summed as the compiled kernel sums it), 1 weighted L1,
            2 weighted L2.
    """

    def __init__(self, weights: np.ndarray | None = None, norm: int = 0) -> None:
        from . import kdtree  # Numba, imported where a tree is made

        self._kd = kdtree
        self._norm = norm
        self._w = np.ones(1) if weights is None else np.asarray(weights, dtype=np.float64)
        self._warm(len(self._w))
        self._reset(1)

    def _warm(self, dim: int) -> None:
        """Compile (or load) the build and query kernels now: a tree is made when a planner's
        solve begins, and it would otherwise load them when it first reaches a full chunk,
        inside the timed search."""
        self._reset(dim)
        self.sync(np.zeros((self._kd.CHUNK, dim)))
        q = np.zeros(dim)
        self.knn(q, 2)
        self.within(q, 0.0)

    def _reset(self, dim: int) -> None:
        self._pts = np.empty((256, dim))
        self._perm = np.empty(256, dtype=np.int64)
        self._sdim = np.zeros(256, dtype=np.int64)
        self._bmin = np.empty((256, dim))
        self._bmax = np.empty((256, dim))
        self._blocks = np.zeros((64, 2), dtype=np.int64)
        self._sizes: list[int] = []
        self._tail = 0
        self._n = 0

    def sync(self, nodes: np.ndarray) -> None:
        """Index the rows of ``nodes`` (N, D) appended since the last call (a shorter set, or
        one of another width, starts afresh)."""
        n = len(nodes)
        if n < self._n or nodes.shape[1] != self._pts.shape[1]:
            self._reset(nodes.shape[1])
        if n == self._n:
            return
        if n > len(self._pts):
            cap = max(n, 2 * len(self._pts))
            pts = np.empty((cap, nodes.shape[1]))
            pts[: self._n] = self._pts[: self._n]
            self._pts = pts
            self._perm = np.concatenate([self._perm, np.empty(cap - len(self._perm), np.int64)])
            self._sdim = np.concatenate([self._sdim, np.zeros(cap - len(self._sdim), np.int64)])
            self._bmin = np.concatenate(
                [self._bmin, np.empty((cap - len(self._bmin), pts.shape[1]))]
            )
            self._bmax = np.concatenate(
                [self._bmax, np.empty((cap - len(self._bmax), pts.shape[1]))]
            )
        self._pts[self._n : n] = nodes[self._n : n]
        self._n = n
        chunk = self._kd.CHUNK
        while self._n - self._tail >= chunk:  # a full chunk: carry into the blocks
            size, hi = chunk, self._tail + chunk
            while self._sizes and self._sizes[-1] == size:
                size += self._sizes.pop()
            self._sizes.append(size)
            self._blocks[len(self._sizes) - 1] = (hi - size, hi)
            self._kd.build(self._pts, self._perm, self._sdim, self._bmin, self._bmax, hi - size, hi)
            self._tail = hi

    def _args(self):
        n_blocks = len(self._sizes)
        return (
            self._pts,
            self._perm,
            self._sdim,
            self._bmin,
            self._bmax,
            self._blocks,
            n_blocks,
            self._tail,
            self._n,
        )

    def knn(self, query: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The k indexed rows nearest to ``query`` (D,), by distance then index: indices (k,),
        distances (k,) (fewer where fewer rows are indexed)."""
        return self._kd.knn(*self._args(), query, k, self._w, self._norm)

    def within(self, query: np.ndarray, radius: float) -> np.ndarray:
        """Indices (ascending) of the indexed rows within ``radius`` of ``query`` (D,)."""
        return self._kd.within(*self._args(), query, radius, self._w, self._norm)


class VectorKDIndex(NearestIndex):
    """cRRT's index: the same vertex as :meth:`VectorSpace.nearest`, found in O(log N).

    The KD-tree finds the least weighted distance ``lo`` in float64 and every vertex within
    ``lo * (1 + SETTLE_RTOL)`` of the query; the torch reduction of the space settles those
    (the first of the least, in index order), as the linear search does. Any vertex whose torch
    distance is least lies within a few ulps of ``lo``, far inside the margin.
    """

    SETTLE_RTOL = 1e-9

    def __init__(self, space: VectorSpace) -> None:
        self.space = space
        self.tree = KDTree(space.weights, space.norm)

    def nearest(self, query, nodes):
        if len(nodes) < LINEAR_BELOW:
            return self.space.nearest(query, nodes)
        self.tree.sync(nodes)
        idx, d = self.tree.knn(query, 2)
        lo = float(d[0])
        if not math.isfinite(lo):  # overflowing coordinates: the linear search copes
            return self.space.nearest(query, nodes)
        bound = lo * (1 + self.SETTLE_RTOL) + 1e-300
        if float(d[1]) > bound:  # one candidate (the usual case): no second search
            near = idx[:1]
        else:
            near = self.tree.within(query, bound)
        return self.space.settle(query, nodes, near)


class ChordKDIndex(NearestIndex):
    """mRRT's index on the compiled path: the kernel's candidates found in O(log N).

    The compiled geodesic-nearest kernel takes the ``n_candidates`` vertices of least chord
    (ties by index) and prunes them by the chord bound of the first snake. The KD-tree finds
    exactly those vertices, with chords computed as the kernel computes them; handed to the
    kernel in index order, they are ordered as it orders them, so it relaxes the same snakes
    and returns the same vertex, length and path.
    """

    def __init__(self, space: CompiledLSMLSpace) -> None:
        self.space = space
        self.tree = KDTree(None, 0)
        self._k = space.n_candidates

    def nearest(self, query, nodes):
        n = len(nodes)
        if self._k <= 0 or n <= max(self._k, LINEAR_BELOW):
            return self.space.nearest(query, nodes)
        self.tree.sync(nodes)
        idx, d = self.tree.knn(query, self._k)
        if not math.isfinite(float(d[-1])):
            return self.space.nearest(query, nodes)
        rows = np.sort(idx)
        near = self.space.nearest(query, nodes[rows])
        near.index = int(rows[near.index])
        return near


def torch_settle(space: VectorSpace, query: np.ndarray, nodes: np.ndarray, near: np.ndarray):
    """The first vertex of least torch distance among candidate rows ``near`` (ascending)."""
    from .space import Nearest

    if len(near) == 1:
        i = int(near[0])
        return Nearest(i, space.distance(nodes[i], query))
    exact = space._reduce(space._weighted_diff(nodes[near], query))
    k = int(exact.argmin())
    return Nearest(int(near[k]), float(exact[k]))
