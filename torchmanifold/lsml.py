"""LSML: the learned warping field H(x) of Locally Smooth Manifold Learning, an RBF-linear model."""

from __future__ import annotations

import torch
from torch import nn

from . import kernels
from ._validation import as_points, positive_int
from .exceptions import DimensionError


class LSML(nn.Module):
    r"""Tangent field :math:`H_\theta(x) \in \mathbb{R}^{D \times d}` of a learned manifold.

    .. math::
        H(x)[r, c] = \text{scale} \sum_k \Theta[r, c, k]\, \phi_k(\tilde x), \qquad
        \phi_k(\tilde x) = \exp(-\|\tilde x - \mu_k\|^2 / 2\sigma^2),
        \quad \tilde x = (x - \text{offset}) / \text{scale}

    The data normalisation (offset, scalar scale = median nearest-neighbour distance) lives in
    buffers, so callers work in original units. The training points are kept as ``anchors``:
    projection starts from the nearest one. The settings of the neighbour graph it was trained
    on (``n_neighbours``, ``cross_neighbours``) are kept too, so that the step size and charts
    rebuild the same graph. Training runs on the CPU; a trained model moves with
    ``model.to(device)``, and projection, snakes and sampling then run where the model is:
    queries are converted to the model's device and dtype (a GPU is optional; CPU is what the
    tests cover). Build with :func:`torchmanifold.fit_lsml` or :func:`torchmanifold.load`; the
    constructor makes an untrained model of the right shapes.

    Args:
        ambient_dim: D.
        manifold_dim: d, with 1 <= d < D.
        n_centres: K RBF centres.
        n_anchors: N training points kept for projection starts.
        constant_feature: append a constant feature (F = K + 1 features instead of K).
        dtype: parameter dtype; float64 is what accuracy claims are made in.
        n_neighbours: k of the k-NN training graph (:attr:`LSMLConfig.n_neighbours`).
        cross_neighbours: forced neighbours per point on each other trajectory in the training
            graph (:attr:`LSMLConfig.cross_neighbours`).
    """

    def __init__(
        self,
        ambient_dim: int,
        manifold_dim: int,
        n_centres: int,
        n_anchors: int,
        constant_feature: bool = False,
        dtype: torch.dtype = torch.float64,
        *,
        n_neighbours: int = 8,
        cross_neighbours: int = 2,
    ) -> None:
        super().__init__()
        positive_int("n_neighbours", n_neighbours)
        positive_int("cross_neighbours", cross_neighbours, minimum=0)
        if not 1 <= manifold_dim < ambient_dim:
            raise DimensionError(
                f"manifold_dim must satisfy 1 <= d < D={ambient_dim}; got d={manifold_dim}"
            )
        self.ambient_dim = ambient_dim
        self.manifold_dim = manifold_dim
        self.n_centres = n_centres
        self.constant_feature = constant_feature
        self.n_neighbours = n_neighbours
        self.cross_neighbours = cross_neighbours
        n_feat = n_centres + int(constant_feature)
        self.theta = nn.Parameter(torch.zeros(ambient_dim, manifold_dim, n_feat, dtype=dtype))
        self.register_buffer("centres", torch.zeros(n_centres, ambient_dim, dtype=dtype))
        self.register_buffer("sigma2", torch.ones((), dtype=dtype))
        self.register_buffer("offset", torch.zeros(ambient_dim, dtype=dtype))
        self.register_buffer("scale", torch.ones((), dtype=dtype))
        self.register_buffer("anchors", torch.zeros(n_anchors, ambient_dim, dtype=dtype))

    @property
    def neighbour_scale(self) -> float:
        """Median nearest-neighbour distance of the training data [original units]."""
        return float(self.scale)

    def extra_repr(self) -> str:
        return (
            f"D={self.ambient_dim}, d={self.manifold_dim}, K={self.n_centres}, "
            f"constant_feature={self.constant_feature}, anchors={self.anchors.shape[0]}, "
            f"graph=(k={self.n_neighbours}, cross={self.cross_neighbours})"
        )

    # -- internal, unchecked paths used in hot loops ------------------------------------------
    def _features_normalised(self, xn: torch.Tensor) -> torch.Tensor:
        """(B, D) normalised points -> (B, F) features (:func:`kernels.rbf_features`)."""
        return kernels.rbf_features(xn, self.centres, self.sigma2, self.constant_feature)

    def _tangents(self, x: torch.Tensor, theta: torch.Tensor | None = None) -> torch.Tensor:
        """(B, D) original-unit points -> (B, D, d) H in original units, unchecked."""
        th = self.theta if theta is None else theta
        return kernels.tangents(
            x, th, self.centres, self.sigma2, self.offset, self.scale, self.constant_feature
        )

    def _basis(self, x: torch.Tensor) -> torch.Tensor:
        """(B, D) -> (B, D, d) orthonormal tangent basis, unchecked."""
        return kernels.tangent_basis(self._tangents(x))

    # -- public API -----------------------------------------------------------------------------
    def _check(self, x) -> torch.Tensor:
        """Validated (B, D) points on the model's device, in its dtype."""
        return as_points(
            "x", x, dim=self.ambient_dim, dtype=self.theta.dtype, device=self.theta.device
        )

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """RBF features of points.

        Args:
            x: (B, D) points in original units.

        Returns:
            (B, F) features, F = K (+1 with the constant feature).
        """
        x = self._check(x)
        return self._features_normalised((x - self.offset) / self.scale)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Warping field H(x).

        Args:
            x: (B, D) points in original units (converted to the model's dtype and device).

        Returns:
            (B, D, d) H(x); its columns span the estimated tangent space, not orthonormal.
        """
        return self._tangents(self._check(x))

    def tangent_basis(self, x: torch.Tensor) -> torch.Tensor:
        """Orthonormalised tangent space orth(H(x)).

        Args:
            x: (B, D) points.

        Returns:
            (B, D, d) orthonormal bases.
        """
        return kernels.tangent_basis(self.forward(x))

    def nearest_anchor(self, x: torch.Tensor, chunk: int = 4096) -> torch.Tensor:
        """Index of the nearest training point of each row of x: (B, D) -> (B,) long."""
        x = self._check(x)
        out = [
            torch.cdist(x[i : i + chunk], self.anchors).argmin(1) for i in range(0, len(x), chunk)
        ]
        return torch.cat(out)
