"""Intrinsic coordinates of a learned manifold: Isomap-style MDS of graph geodesics on the
training points, extended to new points through the tangent basis."""

from __future__ import annotations

import torch

from ._validation import positive_int
from .exceptions import InsufficientDataError
from .fit import stack_data
from .graph import neighbour_pairs
from .lsml import LSML


class Chart:
    """d-dimensional coordinates y(x) of points on a learned manifold, for plots.

    Fit: shortest paths in LSML's neighbour graph of the training points (chord lengths as edge
    weights; Floyd-Warshall, so meant for N up to a few thousand), then classical MDS to d
    dimensions. New points: nearest training point a, then y(x) = y(a) + B_a Q(a)^T (x - a), with
    B_a (d, d) fitted by least squares on a's graph neighbours.

    Args:
        model: the learned manifold (its anchors are the training points).
        data: the training data as given to :func:`torchmanifold.fit_lsml` (for the graph:
            temporal and cross-trajectory neighbours of trajectories).
        n_neighbours: k of the k-NN graph; ``None`` (the default) uses the model's training graph
            (:attr:`LSML.n_neighbours`).
        cross_neighbours: forced neighbours on other trajectories; ``None`` uses the model's.
    """

    @torch.no_grad()
    def __init__(
        self,
        model: LSML,
        data,
        n_neighbours: int | None = None,
        cross_neighbours: int | None = None,
    ) -> None:
        n_neighbours = model.n_neighbours if n_neighbours is None else n_neighbours
        cross_neighbours = model.cross_neighbours if cross_neighbours is None else cross_neighbours
        positive_int("n_neighbours", n_neighbours)
        positive_int("cross_neighbours", cross_neighbours, minimum=0)
        x, ids, temporal = stack_data(data, model.theta.dtype)
        if len(x) <= n_neighbours:
            raise InsufficientDataError(
                f"need more points than n_neighbours={n_neighbours}; got N={len(x)}"
            )
        self.n_neighbours = n_neighbours
        self.cross_neighbours = cross_neighbours
        n = len(x)
        pairs, _ = neighbour_pairs(
            x / model.neighbour_scale, ids, n_neighbours, cross_neighbours, temporal
        )
        dist = torch.full((n, n), float("inf"), dtype=x.dtype)
        dist.fill_diagonal_(0)
        w = (x[pairs[:, 0]] - x[pairs[:, 1]]).norm(dim=1)
        dist[pairs[:, 0], pairs[:, 1]] = w
        dist[pairs[:, 1], pairs[:, 0]] = w
        for k in range(n):
            dist = torch.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
        if not bool(torch.isfinite(dist).all()):
            raise InsufficientDataError("the neighbour graph is disconnected; raise n_neighbours")
        d2 = dist.square()
        j = torch.eye(n, dtype=x.dtype) - 1.0 / n
        b = -0.5 * j @ d2 @ j
        vals, vecs = torch.linalg.eigh(b)
        d = model.manifold_dim
        self.coords = vecs[:, -d:].flip(-1) * vals[-d:].flip(-1).clamp_min(0).sqrt()  # (N, d)
        self.points = x
        self.model = model
        self.geodesics = dist
        # local linear maps from tangent coordinates to chart coordinates
        q = model._basis(x)  # (N, D, d)
        nbrs: list[list[int]] = [[] for _ in range(n)]
        for a, c in pairs.tolist():
            nbrs[a].append(c)
            nbrs[c].append(a)
        self._maps = torch.zeros(n, d, d, dtype=x.dtype)
        for i in range(n):
            nb = torch.tensor(nbrs[i])
            u = (x[nb] - x[i]) @ q[i]  # (k, d) tangent coordinates
            v = self.coords[nb] - self.coords[i]  # (k, d)
            self._maps[i] = torch.linalg.lstsq(u, v).solution.T
        self._basis = q

    @torch.no_grad()
    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        """Chart coordinates of points near the manifold: (B, D) -> (B, d)."""
        x = self.model._check(x)
        i = self.model.nearest_anchor(x)
        u = ((x - self.points[i])[:, None, :] @ self._basis[i])[:, 0]  # (B, d)
        return self.coords[i] + (self._maps[i] @ u[..., None])[..., 0]
