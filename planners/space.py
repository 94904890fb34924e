"""Spaces a tree planner grows in: distance, nearest vertex and steering, and for mRRT projection.

The contract follows OMPL's split (a state space with its metric and local planner, apart from
the planner) and geoopt's ``Manifold`` (project, distance). Points are float64 NumPy arrays:
(D,) points, (N, D) vertex sets, (T, D) paths. The planner loop works in NumPy, and a compiled
backend takes the same arrays.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import torch

from .exceptions import InvalidConfigError
from .nearest import (
    ChordKDIndex,
    LinearIndex,
    NearestIndex,
    VectorKDIndex,
    VectorScanIndex,
    torch_settle,
)

INDEX_KINDS = ("auto", "kdtree", "linear")


@dataclass
class Nearest:
    """The nearest vertex of a query.

    Attributes:
        index: index of the nearest vertex in the vertex set.
        distance: its distance to the query in the space's metric.
        path: (T, D) the local path from the vertex to the query that :meth:`Space.steer`
            walks along, or None for a straight segment.
    """

    index: int
    distance: float
    path: np.ndarray | None = None


class Space(ABC):
    """The geometry of a tree planner: a metric, its nearest-vertex search and steering."""

    @abstractmethod
    def distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Distance of two points (D,), (D,) in the space's metric."""

    def lower_bound(self, a: np.ndarray, b: np.ndarray) -> float:
        """A cheap lower bound of :meth:`distance` (by default the distance itself)."""
        return self.distance(a, b)

    def screen(self, a: np.ndarray, b: np.ndarray) -> float:
        """An estimate of :meth:`lower_bound` within a relative 1e-12 of it, cheaper or equal
        (by default the bound itself). The planner computes the bound itself only where the
        estimate could matter."""
        return self.lower_bound(a, b)

    @abstractmethod
    def nearest(self, query: np.ndarray, nodes: np.ndarray) -> Nearest:
        """The vertex of ``nodes`` (N, D) nearest to ``query`` (D,)."""

    @abstractmethod
    def steer(self, near: Nearest, nodes: np.ndarray, query: np.ndarray, dx: float) -> np.ndarray:
        """The point (D,) one step of length dx from ``nodes[near.index]`` toward ``query``
        (``query`` itself where it is closer than dx)."""

    def target(self, q_rand: np.ndarray) -> np.ndarray | None:
        """The point to grow toward from a random point; None discards the iteration."""
        return q_rand

    def steer_and_check(self, near, nodes, query, dx, land, lower, upper, tiny):
        """One step and the checks it must pass before its evaluation: (q_new (D,), verdict),
        the verdict :func:`planners.step_kernels.classify`'s (OK, DEGENERATE or OUTSIDE).

        Args:
            near: the nearest vertex (of ``nodes`` (N, D)) to ``query`` (D,).
            dx: step size; land: a query within dx is taken as the step itself (else
                :meth:`steer` decides).
            lower, upper: (D,) bounds; tiny: a step with no coordinate change above this is of
                zero length.
        """
        from .step_kernels import classify

        if land and near.distance <= dx:
            q_new = query.copy()
        else:
            q_new = self.steer(near, nodes, query, dx)
        return q_new, classify(q_new, nodes[near.index], lower, upper, tiny)

    def index(self, kind: str = "auto") -> NearestIndex:
        """A nearest-vertex index of one growing vertex set (:mod:`planners.nearest`):
        "linear" (the reference, :meth:`nearest` itself), "kdtree" (an incremental KD-tree
        where this space has one, else the linear one) or "auto" (the one measured faster for
        this space; ``benchmarks/bench_planner_scaling.py``). All give the same answers."""
        return LinearIndex(self)


class VectorSpace(Space):
    r"""The box of cRRT with the metric :math:`\sum_i w_i |a_i - b_i|` (``norm=1``) or
    :math:`\sqrt{\sum_i w_i^2 (a_i - b_i)^2}` (``norm=2``) and straight-line steering.

    Every distance it returns is computed by the same torch reduction as the all-torch cRRT
    before it, so trees are bit-identical to it (NumPy's summation order differs from torch's
    in the last bit, and a tree amplifies that). The nearest-vertex search screens all
    vertices in NumPy first (for ``norm=2`` by one matrix-vector product with cached squared
    vertex norms) and settles only the few within rounding of the least in torch.

    The cache of squared norms assumes what the planner loop does: a vertex set grows by
    appending rows to one buffer and never changes a row. Another array is screened afresh.

    Args:
        weights: (D,) positive weights w_i.
        norm: 1 or 2.
    """

    def __init__(self, weights: np.ndarray, norm: int = 1) -> None:
        if norm not in (1, 2):
            raise InvalidConfigError(f"norm must be 1 or 2; got {norm!r}")
        from .step_kernels import (  # Numba, imported where a space is made
            steer_and_check,
            toward,
            weighted_distance,
        )
        from .torch_norm import NONE, matching_form

        self.weights = np.ascontiguousarray(weights, dtype=np.float64)
        self._pair_distance, self._toward = weighted_distance, toward
        self._steer_and_check = steer_and_check
        w = self.weights  # compile or load the kernels here, not inside a planner's timed solve
        weighted_distance(w, w, w, norm), toward(w, w, 0.5)
        steer_and_check(w[None], 0, w, 1.0, 0.5, w, w, 0.0)
        self._w = torch.from_numpy(self.weights)
        self._w2 = self.weights * self.weights
        self.norm = norm
        self.norm_form = NONE
        """The form of :mod:`planners.torch_norm` that computes this space's ``norm=2``
        reduction as torch does (checked against torch here), or NONE (norm 1, or none matched):
        compiled searches then compute the distance of their vertex inline."""
        if norm == 2 and type(self).reduce is VectorSpace.reduce:  # an own reduce is called
            self.norm_form = matching_form(len(self.weights))
        self._own_steer = type(self).steer is not VectorSpace.steer
        self._buf: np.ndarray | None = None  # the buffer whose rows' squared norms are cached
        self._sq = np.empty(256)
        self._n = 0  # rows of _buf whose squared norms are in _sq
        self._sq_max = 0.0  # their largest

    def distances_torch(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        """The metric in torch: (N, D), (N, D) or (D,) -> (N,) or ()."""
        return self.reduce((a - b).abs() * self._w)

    def distance(self, a, b):
        return float(self._reduce(self._weighted_diff(a, b)))

    def _weighted_diff(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """|a - b| * w elementwise in NumPy: (N, D) or (D,). Each element is one correctly
        rounded IEEE operation, so it equals torch's bit for bit; only the reduction must be
        torch's (its summation order differs from NumPy's)."""
        return np.abs(a - b) * self.weights

    def _reduce(self, diff: np.ndarray) -> torch.Tensor:
        """The torch reduction of :meth:`distances_torch` over the last axis of ``diff``."""
        return self.reduce(torch.from_numpy(diff))

    def reduce(self, diff: torch.Tensor, out: torch.Tensor | None = None) -> torch.Tensor:
        """The metric's torch reduction over the last axis of weighted differences ``|a - b| *
        w`` (N, D) or (D,), into ``out`` where given: the one definition of every distance of
        this space."""
        if self.norm == 1:
            return torch.sum(diff, -1, out=out)
        return torch.linalg.vector_norm(diff, 2, -1, out=out)

    def screen(self, a: np.ndarray, b: np.ndarray) -> float:
        """:meth:`distance` summed in coordinate order by one compiled call: equal to it within
        a relative ``(D + 5) * 2**-52`` (not bit-equal)."""
        a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        return self._pair_distance(a, b, self.weights, self.norm)

    def _squared_norms(self, nodes: np.ndarray) -> np.ndarray:
        base = nodes.base if nodes.base is not None else nodes
        n = len(nodes)
        if base is not self._buf or self._n > n or not nodes.flags.c_contiguous:
            self._buf, self._n, self._sq_max = base, 0, 0.0
        if len(self._sq) < n:
            self._sq = np.concatenate([self._sq[: self._n], np.empty(max(n, 2 * len(self._sq)))])
        k = self._n
        if k < n:
            new = nodes[k:]
            self._sq[k:n] = (new * new) @ self._w2
            m = float(self._sq[k:n].max())
            if math.isnan(m) or m > self._sq_max:  # NaN sticks, as in np.max
                self._sq_max = m
            self._n = n
        return self._sq[:n]

    def nearest(self, query, nodes):
        # an overflowing screen (coordinates near 1e154) is caught below, so it does not warn
        with np.errstate(over="ignore", invalid="ignore"):
            if self.norm == 2:
                # |x - q|_w^2 = |x|_w^2 - 2 x.(w^2 q) + |q|_w^2, exact up to cancellation
                sq = self._squared_norms(nodes)
                wq = self._w2 * query
                d = sq - 2.0 * (nodes @ wq)
                lo = float(d.min())
                margin = 1e-9 * (self._sq_max + float(query @ wq)) + 1e-300
            else:
                d = np.abs(nodes - query) @ self.weights
                lo = float(d.min())
                margin = 1e-12 * lo + 1e-300
            near = np.flatnonzero(d <= lo + margin)  # every vertex that may be least in torch
        if len(near) == 0:  # the screen overflowed (coordinates near 1e154): settle all in torch
            near = np.arange(len(nodes))
        return self.settle(query, nodes, near)

    def settle(self, query: np.ndarray, nodes: np.ndarray, near: np.ndarray) -> Nearest:
        """The first vertex of least torch distance to ``query`` (D,) among the rows ``near``
        (K,) (ascending indices into ``nodes`` (N, D))."""
        return torch_settle(self, query, nodes, near)

    def index(self, kind="auto"):
        # "auto" is the compiled linear screen: in cRRT's 10-D boxes random queries lie far
        # from the tree, where a KD-tree prunes little (benchmarks/bench_planner_scaling.py);
        # a subclass with its own nearest() is searched by it
        if kind == "kdtree":
            return VectorKDIndex(self)
        own = type(self).nearest is not VectorSpace.nearest
        return LinearIndex(self) if kind == "linear" or own else VectorScanIndex(self)

    def steer(self, near, nodes, query, dx):
        if near.distance <= dx:
            return query.copy()
        return self._toward(nodes[near.index], query, dx / near.distance)

    def steer_and_check(self, near, nodes, query, dx, land, lower, upper, tiny):
        if self._own_steer:  # a subclass's steer decides
            return super().steer_and_check(near, nodes, query, dx, land, lower, upper, tiny)
        # one compiled call: a step within dx lands on the query whether or not land asks it
        return self._steer_and_check(nodes, near.index, query, near.distance, dx, lower, upper,
                                     tiny)  # fmt: skip


class ManifoldSpace(Space):
    """A space on a learned manifold: random points are projected onto it, distances are
    geodesic and steps walk along geodesics (mRRT).

    The chord is a lower bound of the geodesic distance: :meth:`lower_bound` returns it.
    """

    @abstractmethod
    def project(self, x: np.ndarray) -> tuple[np.ndarray, bool]:
        """The projection (D,) of a point onto the manifold and whether it converged."""

    def target(self, q_rand):
        point, ok = self.project(q_rand)
        return point if ok else None

    def lower_bound(self, a, b):
        return float(np.linalg.norm(a - b))

    def steer(self, near, nodes, query, dx):
        return self.walk(near.path, dx)

    @abstractmethod
    def walk(self, path: np.ndarray, dx: float) -> np.ndarray:
        """The point (D,) at arc length dx along a (T, D) path (its end if shorter)."""

    @abstractmethod
    def tangent_basis(self, x: np.ndarray) -> np.ndarray:
        """(D, d) orthonormal tangent basis at a point (D,) near the manifold."""

    @property
    @abstractmethod
    def anchors(self) -> np.ndarray:
        """(N, D) the training points the manifold was learned from."""


class TorchLSMLSpace(ManifoldSpace):
    """An LSML manifold through torchmanifold's ``Projection``, ``Snake`` and ``walk``: the
    reference implementation, for any device and dtype.

    Args:
        model: the learned manifold.
        projection: projection settings (random points and snake chords).
        snake: snake settings (GEODESIC_D, STEP and the goal distance).
    """

    def __init__(self, model, projection=None, snake=None) -> None:
        from torchmanifold import Projection, Snake, walk

        self.model = model
        self._projection = Projection(model, projection)
        self._snake = Snake(model, snake, projection)
        self._walk = walk

    def _t(self, x: np.ndarray) -> torch.Tensor:
        m = self.model
        return torch.from_numpy(x).to(device=m.theta.device, dtype=m.theta.dtype)

    @staticmethod
    def _np(x: torch.Tensor) -> np.ndarray:
        return x.detach().to(device="cpu", dtype=torch.float64).numpy()

    def project(self, x):
        res = self._projection(self._t(x)[None])
        return self._np(res.points[0]), bool(res.converged[0])

    def projection_distance(self, x: np.ndarray) -> np.ndarray:
        """Distances (N,) of points (N, D) from their projections onto the manifold."""
        return self._np(self._projection(self._t(x)).distance)

    def distance(self, a, b):
        return float(self._snake.distance(self._t(a)[None], self._t(b)[None])[0])

    def lower_bound(self, a, b):
        # the torch reduction of the previous code: a different last bit moves the best vertex
        return float(torch.linalg.vector_norm(torch.from_numpy(a) - torch.from_numpy(b)))

    def nearest(self, query, nodes):
        near = self._snake.nearest(self._t(query)[None], self._t(nodes))
        return Nearest(int(near.index[0]), float(near.distance[0]), self._np(near.paths[0]))

    def walk(self, path, dx):
        return self._np(self._walk(self._t(path)[None], dx).points[0])

    def tangent_basis(self, x):
        return self._np(self.model.tangent_basis(self._t(x)[None])[0])

    @property
    def anchors(self):
        return self._np(self.model.anchors)


class CompiledLSMLSpace(ManifoldSpace):
    """An LSML manifold through ``torchmanifold.compiled.CompiledManifold``: per-point compiled
    kernels for the CPU in float64 (the hot loop of mRRT). The torch space stays the reference.

    Args:
        model: the learned manifold (CPU, float64).
        projection: projection settings.
        snake: snake settings.

    Raises:
        InvalidConfigError: torchmanifold has no compiled backend, or it is unavailable here.
    """

    def __init__(self, model, projection=None, snake=None) -> None:
        from torchmanifold import ProjectionConfig, SnakeConfig

        cm = compiled_manifold_class()
        if cm is None or not cm.available():
            raise InvalidConfigError(
                "backend 'compiled' needs torchmanifold.compiled.CompiledManifold, which is not "
                "available here; use backend='torch' or 'auto'"
            )
        if not _cpu_float64(model):
            raise InvalidConfigError(
                "backend 'compiled' needs a model on the CPU in float64; got "
                f"{model.theta.device.type} {model.theta.dtype}; use backend='torch' or 'auto'"
            )
        self.model = model
        self._cm = cm(model, projection or ProjectionConfig(), snake or SnakeConfig())

    def project(self, x):
        point, ok, _ = self._cm.project(np.ascontiguousarray(x, dtype=np.float64))
        return np.asarray(point, dtype=np.float64), bool(ok)

    def distance(self, a, b):
        return float(self._cm.snake(a, b)[1])

    def nearest(self, query, nodes):
        i, length, path = self._cm.nearest(query, np.ascontiguousarray(nodes))
        return Nearest(int(i), float(length), np.asarray(path, dtype=np.float64))

    @property
    def n_candidates(self) -> int:
        """Chord-nearest candidates of each geodesic nearest query (0: all vertices)."""
        cfg = getattr(self._cm, "snake_config", None)  # a stand-in without one: linear search
        return 0 if cfg is None else int(cfg.n_candidates)

    def index(self, kind="auto"):
        return LinearIndex(self) if kind == "linear" else ChordKDIndex(self)

    def walk(self, path, dx):
        return np.asarray(self._cm.walk(path, dx), dtype=np.float64)

    def tangent_basis(self, x):
        t = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float64))[None]
        with torch.no_grad():
            return self.model.tangent_basis(t)[0].numpy()

    @property
    def anchors(self):
        return self.model.anchors.detach().numpy()


def _cpu_float64(model) -> bool:
    return model.theta.device.type == "cpu" and model.theta.dtype == torch.float64


def compiled_manifold_class():
    """``torchmanifold.compiled.CompiledManifold``, or None where torchmanifold has none."""
    try:
        from torchmanifold.compiled import CompiledManifold
    except ImportError:
        return None
    return CompiledManifold


def lsml_space(model, projection=None, snake=None, backend: str = "torch") -> ManifoldSpace:
    """The manifold space of an LSML model for a backend.

    Args:
        model: the learned manifold.
        projection: projection settings.
        snake: snake settings.
        backend: "torch" (reference), "compiled" (raises where unavailable), or "auto"
            (compiled when the model is on the CPU in float64 and the compiled backend is
            available, else torch).
    """
    if backend == "torch":
        return TorchLSMLSpace(model, projection, snake)
    if backend == "compiled":
        return CompiledLSMLSpace(model, projection, snake)
    if backend == "auto":
        cm = compiled_manifold_class()
        if _cpu_float64(model) and cm is not None and cm.available():
            return CompiledLSMLSpace(model, projection, snake)
        return TorchLSMLSpace(model, projection, snake)
    raise InvalidConfigError(f"backend must be 'torch', 'compiled' or 'auto'; got {backend!r}")
