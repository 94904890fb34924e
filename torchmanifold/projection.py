"""Batched projection of points onto a learned manifold by tangent-space gradient steps."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from .config import ProjectionConfig
from .exceptions import DimensionError
from .kernels import projection_step
from .lsml import LSML


@dataclass
class ProjectionResult:
    """Outcome of a batched projection.

    Attributes:
        points: (B, D) projected points x'.
        converged: (B,) bool, tangential residual under tolerance before the iteration cap.
        iterations: (B,) long, iterations each point used.
        residual: (B,) tangential residual ||Q(x')^T (x - x')|| [original units].
        distance: (B,) ||x - x'|| [original units].
    """

    points: torch.Tensor
    converged: torch.Tensor
    iterations: torch.Tensor
    residual: torch.Tensor
    distance: torch.Tensor


class Projection(nn.Module):
    r"""Project points onto the manifold learned by an :class:`LSML` model.

    Starting at the nearest training point, iterate
    :math:`x' \leftarrow x' + \alpha\, Q Q^\top (x - x')` with :math:`Q = \mathrm{orth}(H(x'))`
    (seed section 3.2), each step capped at ``max_step`` neighbour scales, until the tangential
    residual :math:`\|Q^\top (x - x')\|` is below ``tol`` neighbour scales. Points that have
    converged are frozen, so the cost falls as the batch converges.

    Args:
        model: the learned manifold.
        config: step size, cap, tolerance and iteration budget.
    """

    def __init__(self, model: LSML, config: ProjectionConfig | None = None) -> None:
        super().__init__()
        self.model = model
        self.config = config or ProjectionConfig()

    @torch.no_grad()
    def forward(self, x: torch.Tensor, start: torch.Tensor | None = None) -> ProjectionResult:
        """Project a batch.

        Args:
            x: (B, D) points to project (original units).
            start: optional (B, D) start points on the manifold; default the nearest training
                point of each row.

        Returns:
            A :class:`ProjectionResult`.
        """
        m = self.model
        x = m._check(x)
        if start is None:
            cur = m.anchors[m.nearest_anchor(x)].clone()
        else:
            cur = m._check(start).clone()
            if cur.shape != x.shape:
                raise DimensionError(
                    f"start must have the shape of x {tuple(x.shape)}; got {tuple(cur.shape)}"
                )
        return self._iterate(x, cur)

    def _iterate(self, x: torch.Tensor, cur: torch.Tensor) -> ProjectionResult:
        cfg, m = self.config, self.model
        cap, atol = cfg.max_step * m.neighbour_scale, cfg.tol * m.neighbour_scale
        b = len(x)
        dev = x.device
        iters = torch.zeros(b, dtype=torch.long, device=dev)
        residual = torch.full((b,), float("inf"), dtype=x.dtype, device=dev)
        alpha = torch.full((b,), cfg.step_size, dtype=x.dtype, device=dev)
        active = torch.arange(b, device=dev)
        for _ in range(cfg.max_iter + 1):
            if len(active) == 0:
                break
            xa, ca = x[active], cur[active]
            q = m._basis(ca)  # (A, D, d)
            res, alpha[active], step = projection_step(
                q, xa, ca, alpha[active], residual[active], cfg.step_size, cap
            )
            residual[active] = res
            move = res > atol + cfg.rtol * (xa - ca).norm(dim=1)
            move &= iters[active] < cfg.max_iter
            cur[active[move]] = ca[move] + step[move]
            iters[active[move]] += 1
            active = active[move]
        dist = (x - cur).norm(dim=1)
        converged = residual <= atol + cfg.rtol * dist
        return ProjectionResult(cur, converged, iters, residual, dist)
