"""Geodesics on a learned manifold by active-contour snakes: lengths, steps and nearest nodes."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from ._validation import positive
from .config import ProjectionConfig, SnakeConfig
from .exceptions import DimensionError
from .kernels import polyline_lengths, snake_step
from .lsml import LSML
from .projection import Projection


@dataclass
class SnakeResult:
    """Relaxed snakes.

    Attributes:
        paths: (B, T, D) points from a (index 0) to b (index T-1).
        lengths: (B,) polyline lengths [original units], the geodesic estimates.
        iterations: (B,) long, relaxation iterations each snake used; each stops on its own
            test, so a snake's result does not depend on the rest of its batch.
    """

    paths: torch.Tensor
    lengths: torch.Tensor
    iterations: torch.Tensor


@dataclass
class StepResult:
    """A step of geodesic length dx from a toward b.

    Attributes:
        points: (B, D) the reached points.
        reached: (B,) bool, the geodesic to b was no longer than dx, so the point is b.
        travelled: (B,) geodesic length actually travelled (min(dx, length)).
        lengths: (B,) full geodesic length a -> b.
        paths: (B, T, D) the snakes the steps walked along.
    """

    points: torch.Tensor
    reached: torch.Tensor
    travelled: torch.Tensor
    lengths: torch.Tensor
    paths: torch.Tensor


@dataclass
class NearestResult:
    """Geodesic nearest nodes.

    Attributes:
        index: (B,) long, index of the geodesically nearest node of each query.
        distance: (B,) its geodesic distance.
        candidates: (B, C) the Euclidean-nearest node indices considered (the pre-filter).
        paths: (B, T, D) the winning snakes, from the node to the query.
        n_snakes: snakes actually relaxed (the chord bound prunes the rest).
    """

    index: torch.Tensor
    distance: torch.Tensor
    candidates: torch.Tensor
    paths: torch.Tensor
    n_snakes: int


class Snake(nn.Module):
    r"""Batched geodesics between pairs of points on an :class:`LSML` manifold.

    A snake of T points starts on the chord from a to b, its interior points projected onto the
    manifold; it is then relaxed by the tangent-projected gradient of
    :math:`\tfrac12 \sum_k \|\chi_{k+1} - \chi_k\|^2` (seed section 3.2),
    :math:`\chi_k \leftarrow \chi_k - \alpha Q Q^\top (2\chi_k - \chi_{k-1} - \chi_{k+1})`,
    moving only along tangents so the points stay on the manifold.

    Args:
        model: the learned manifold.
        config: snake size, step and budgets.
        projection: settings of the projection of the initial chord.
    """

    def __init__(
        self,
        model: LSML,
        config: SnakeConfig | None = None,
        projection: ProjectionConfig | None = None,
    ) -> None:
        super().__init__()
        self.model = model
        self.config = config or SnakeConfig()
        self.projection = Projection(model, projection)

    def _pair(self, a, b) -> tuple[torch.Tensor, torch.Tensor]:
        a, b = self.model._check(a), self.model._check(b)
        if a.shape != b.shape:
            raise DimensionError(
                f"a and b must have the same shape; got {tuple(a.shape)} and {tuple(b.shape)}"
            )
        return a, b

    @torch.no_grad()
    def forward(self, a: torch.Tensor, b: torch.Tensor) -> SnakeResult:
        """Relax snakes between paired end points.

        Args:
            a: (B, D) start points (on the manifold).
            b: (B, D) end points (on the manifold).

        Returns:
            A :class:`SnakeResult`; ``lengths`` are the geodesic distances.
        """
        a, b = self._pair(a, b)
        return self._relax(a, b)

    def _relax(self, a: torch.Tensor, b: torch.Tensor) -> SnakeResult:
        cfg, m = self.config, self.model
        t = cfg.n_points
        s = torch.linspace(0, 1, t, dtype=a.dtype, device=a.device)[None, :, None]
        chord = a[:, None] + s * (b - a)[:, None]  # (B, T, D)
        bsz, dim = a.shape
        if t <= 2:
            zero = torch.zeros(bsz, dtype=torch.long, device=a.device)
            return SnakeResult(chord, polyline_lengths(chord), zero)
        inner = chord[:, 1:-1]  # (B, T-2, D)
        # start each chord point's projection at the nearest of its end points and the anchors
        ends = torch.where((s[:, 1:-1] <= 0.5), a[:, None], b[:, None])  # (B, T-2, D)
        flat, ends = inner.reshape(-1, dim), ends.reshape(-1, dim)
        anchor = m.anchors[m.nearest_anchor(flat)]
        use_end = (flat - ends).norm(dim=1) <= (flat - anchor).norm(dim=1)
        start = torch.where(use_end[:, None], ends, anchor)
        inner = self.projection(flat, start=start).points.reshape(bsz, t - 2, dim)
        path = torch.cat([a[:, None], inner, b[:, None]], 1)
        cap = cfg.max_step * m.neighbour_scale
        length = polyline_lengths(path)
        iters = torch.zeros(bsz, dtype=torch.long, device=a.device)
        active = torch.arange(bsz, device=a.device)
        for _ in range(cfg.n_iter):
            if len(active) == 0:
                break
            p = path[active]
            q = m._basis(p[:, 1:-1].reshape(-1, dim))  # (A(T-2), D, d)
            flat = snake_step(q, p, cfg.step_size, cap)
            path[active, 1:-1] = flat.reshape(len(active), t - 2, dim)
            new = polyline_lengths(path[active])
            change = (length[active] - new).abs() / new.clamp_min(torch.finfo(new.dtype).tiny)
            length[active] = new
            iters[active] += 1
            active = active[change >= cfg.rtol]
        return SnakeResult(path, length, iters)

    def distance(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        """Geodesic distance of paired points: (B, D), (B, D) -> (B,)."""
        return self.forward(a, b).lengths

    @torch.no_grad()
    def step(self, a: torch.Tensor, b: torch.Tensor, dx: float) -> StepResult:
        """Walk from a toward b along the snake by geodesic length dx (mRRT's STEP).

        Args:
            a: (B, D) start points.
            b: (B, D) targets.
            dx: geodesic step length [original units], > 0.

        Returns:
            A :class:`StepResult`; where the geodesic is shorter than dx, the point is b.
        """
        positive("dx", dx)
        return walk(self.forward(a, b).paths, dx)

    @torch.no_grad()
    def nearest(
        self, queries: torch.Tensor, nodes: torch.Tensor, n_candidates: int | None = None
    ) -> NearestResult:
        """Geodesically nearest node of each query (mRRT's GEODESIC_D).

        Only the ``n_candidates`` Euclidean-nearest nodes are considered (a pre-filter; 0 or
        >= M means all nodes). Among them the search is exact: a snake is never shorter than its
        chord, so after relaxing the chord-nearest candidate's snake (length g), only
        candidates with chord < g can still win, and only their snakes are relaxed. The
        pre-filter itself can miss a node that is far in chord distance yet near along the
        manifold; its miss rate is measured in the tests and benchmarks.

        Args:
            queries: (B, D) points.
            nodes: (M, D) candidate nodes.
            n_candidates: overrides ``config.n_candidates``.

        Returns:
            A :class:`NearestResult` whose ``paths`` run from the chosen node to the query.
        """
        m = self.model
        queries, nodes = m._check(queries), m._check(nodes)
        c = self.config.n_candidates if n_candidates is None else n_candidates
        mm = len(nodes)
        c = mm if c <= 0 or c >= mm else c
        chord, cand = torch.cdist(queries, nodes).topk(c, dim=1, largest=False)  # (B, C) sorted
        bsz = len(queries)
        first = self._relax(nodes[cand[:, 0]], queries)
        best_len, best_path = first.lengths.clone(), first.paths.clone()
        best_idx = cand[:, 0].clone()
        n_snakes = bsz
        rest = chord[:, 1:] < best_len[:, None]  # (B, C-1): may still beat the first
        qi, ci = rest.nonzero(as_tuple=True)
        if len(qi):
            res = self._relax(nodes[cand[qi, ci + 1]], queries[qi])
            n_snakes += len(qi)
            for k in torch.argsort(res.lengths).tolist():  # shortest first per query
                q = int(qi[k])
                if res.lengths[k] < best_len[q]:
                    best_len[q] = res.lengths[k]
                    best_path[q] = res.paths[k]
                    best_idx[q] = cand[q, int(ci[k]) + 1]
        return NearestResult(best_idx, best_len, cand, best_path, n_snakes)


def walk(paths: torch.Tensor, dx: float) -> StepResult:
    """Points at arc length dx along polylines (the end point where a path is shorter).

    A one-point path (T = 1) has length 0: its point is the result, with ``reached`` True and
    ``travelled`` 0.

    Args:
        paths: (B, T, D) polylines, e.g. relaxed snakes, T >= 1.
        dx: arc length from each path's first point, > 0.

    Returns:
        A :class:`StepResult` with ``paths`` set to the input.

    Raises:
        DimensionError: ``paths`` is not (B, T, D) with T >= 1.
    """
    positive("dx", dx)
    if paths.dim() != 3 or paths.shape[1] < 1:
        raise DimensionError(
            f"paths must have shape (B, T, D) with T >= 1; got {tuple(paths.shape)}"
        )
    if paths.shape[1] == 1:
        zero = torch.zeros(len(paths), dtype=paths.dtype, device=paths.device)
        reached = torch.ones(len(paths), dtype=torch.bool, device=paths.device)
        return StepResult(paths[:, 0].clone(), reached, zero, zero.clone(), paths)
    seg = (paths[:, 1:] - paths[:, :-1]).norm(dim=-1)  # (B, T-1)
    cum = torch.cat([torch.zeros_like(seg[:, :1]), seg.cumsum(1)], 1)  # (B, T)
    lengths = cum[:, -1]
    travelled = torch.clamp(lengths, max=dx)
    k = torch.searchsorted(cum.contiguous(), travelled[:, None].contiguous())[:, 0] - 1
    k = k.clamp(0, seg.shape[1] - 1)
    rows = torch.arange(len(paths), device=paths.device)
    lo, hi = paths[rows, k], paths[rows, k + 1]
    tiny = torch.finfo(paths.dtype).tiny
    frac = ((travelled - cum[rows, k]) / seg[rows, k].clamp_min(tiny)).clamp(0, 1)
    pts = lo + frac[:, None] * (hi - lo)
    reached = lengths <= dx
    pts = torch.where(reached[:, None], paths[:, -1], pts)
    return StepResult(pts, reached, travelled, lengths, paths)
