"""Accuracy of a learned manifold against a synthetic ground truth, and the local-PCA baseline."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import torch

from .config import LSMLConfig
from .datasets import Embedded, Sphere
from .fit import fit_lsml
from .linalg import principal_angle_sin2, singular_value_ratio
from .projection import Projection
from .snake import Snake


def local_pca_basis(train: torch.Tensor, queries: torch.Tensor, k: int, d: int) -> torch.Tensor:
    """Baseline tangent space: top-d principal directions of the k nearest training points.

    Args:
        train: (N, D) training points.
        queries: (B, D) query points.
        k: neighbours.
        d: dimension.

    Returns:
        (B, D, d) orthonormal bases.
    """
    idx = torch.cdist(queries, train).topk(k, dim=1, largest=False).indices  # (B, k)
    nb = train[idx]
    c = nb - nb.mean(1, keepdim=True)
    _, vecs = torch.linalg.eigh(c.transpose(1, 2) @ c)
    return vecs[..., -d:]


def normal_offsets(ds: Embedded, x: torch.Tensor, dist: float, seed: int) -> torch.Tensor:
    """Push manifold points ``dist`` off along random unit normal directions: (B, D) -> (B, D)."""
    q = ds.tangent_basis(x)
    r = torch.randn(x.shape, generator=torch.Generator().manual_seed(seed), dtype=x.dtype)
    r = r - (q @ (q.transpose(1, 2) @ r[..., None]))[..., 0]
    return x + dist * r / r.norm(dim=1, keepdim=True)


def geodesic_pairs(
    ds: Embedded, n: int, seed: int, lo: float, hi: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """n pairs of manifold points whose true geodesic distance lies in [lo, hi]."""
    a_all, b_all = [], []
    s = seed
    got = 0
    while got < n:
        a, b = ds.sample(4 * n, seed=s), ds.sample(4 * n, seed=s + 7919)
        g = ds.geodesic(a, b)
        keep = (g >= lo) & (g <= hi)
        a_all.append(a[keep])
        b_all.append(b[keep])
        got += int(keep.sum())
        s += 1
    return torch.cat(a_all)[:n], torch.cat(b_all)[:n]


@dataclass
class AccuracyReport:
    """Held-out accuracy of one fitted manifold (all distances in original units)."""

    dataset: str
    n_train: int
    tangent_error_mean: float
    tangent_error_median: float
    pca_tangent_error_mean: float
    pca_tangent_error_median: float
    rank_deficient_share: float
    projection_converged_share: float
    projection_error_median: float
    projection_error_p95: float
    geodesic_rel_error_median: float
    geodesic_rel_error_p95: float
    heldout_pair_error: float
    train_time_s: float

    def as_dict(self) -> dict:
        return asdict(self)


def evaluate(
    ds: Embedded,
    n_train: int,
    config: LSMLConfig | None = None,
    seed: int = 0,
    n_test: int = 500,
    n_pairs: int = 200,
    offset: float = 0.1,
) -> AccuracyReport:
    """Fit LSML on ``n_train`` samples of ``ds`` and measure it on held-out points.

    Tangent error: mean sin^2 of principal angles to the true tangent space (and the same for
    local PCA of the 8 nearest training points). Projection: points pushed ``offset`` off
    along normals, distance of their projection to the true manifold. Geodesics: relative snake
    error; sphere pairs 20 to 90 degrees apart, otherwise pairs 1 to 3 neighbour scales x 10.
    """
    train = ds.sample(n_train, seed=seed + 1)
    test = ds.sample(n_test, seed=seed + 1000)
    t0 = time.perf_counter()
    model, rep = fit_lsml(train, config)
    t_train = time.perf_counter() - t0
    d = model.manifold_dim
    with torch.no_grad():
        truth = ds.tangent_basis(test)
        tan = principal_angle_sin2(model.tangent_basis(test), truth)
        pca = principal_angle_sin2(local_pca_basis(train, test, 8, d), truth)
        ratio = singular_value_ratio(model(test))
        proj = Projection(model)(normal_offsets(ds, test, offset, seed + 2))
        perr = ds.distance(proj.points)
        if isinstance(ds, Sphere):
            r = ds.radius
            a, b = geodesic_pairs(ds, n_pairs, seed + 3, r * math.radians(20), r * math.radians(90))
        else:
            s = model.neighbour_scale
            a, b = geodesic_pairs(ds, n_pairs, seed + 3, 10 * s, 30 * s)
        gerr = (Snake(model)(a, b).lengths - ds.geodesic(a, b)).abs() / ds.geodesic(a, b)
    return AccuracyReport(
        dataset=type(ds).__name__,
        n_train=n_train,
        tangent_error_mean=float(tan.mean()),
        tangent_error_median=float(tan.median()),
        pca_tangent_error_mean=float(pca.mean()),
        pca_tangent_error_median=float(pca.median()),
        rank_deficient_share=float((ratio < 0.1).double().mean()),
        projection_converged_share=float(proj.converged.double().mean()),
        projection_error_median=float(perr.median()),
        projection_error_p95=float(perr.quantile(0.95)),
        geodesic_rel_error_median=float(gerr.median()),
        geodesic_rel_error_p95=float(gerr.quantile(0.95)),
        heldout_pair_error=rep.heldout_error,
        train_time_s=t_train,
    )


__all__ = ["AccuracyReport", "evaluate", "local_pca_basis", "normal_offsets", "geodesic_pairs"]
