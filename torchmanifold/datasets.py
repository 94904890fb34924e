"""Synthetic manifolds embedded in R^D with ground-truth projection, tangent space and geodesics.

Each manifold lives in a native space R^m (m = 2 or 3) and is embedded by a random orthogonal
map E (D, m) drawn from the seed: x = E y. Ground truth acts on ambient points by first mapping
them back (y = E^T x; the orthogonal complement is dropped, which is exact for projection).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ._validation import as_points, non_negative, positive, positive_int
from .exceptions import DimensionError, InvalidArgumentError


def _orthogonal(dim: int, m: int, gen: torch.Generator, dtype) -> torch.Tensor:
    q, r = torch.linalg.qr(torch.randn(dim, m, generator=gen, dtype=dtype))
    return q * torch.sign(torch.diagonal(r))


@dataclass
class Embedded:
    """Base of the synthetic manifolds: embedding, sampling and the shared ground-truth API.

    Attributes:
        ambient_dim: D.
        seed: seed of the embedding (and default seed of sampling).
        noise: standard deviation of isotropic ambient noise added by :meth:`sample`.
    """

    ambient_dim: int = 10
    seed: int = 0
    noise: float = 0.0
    native_dim = 3
    manifold_dim = 2

    def __post_init__(self) -> None:
        positive_int("ambient_dim", self.ambient_dim)
        non_negative("noise", self.noise)
        if self.ambient_dim < self.native_dim:
            raise DimensionError(
                f"ambient_dim must be >= {self.native_dim} for {type(self).__name__}; "
                f"got {self.ambient_dim}"
            )
        gen = torch.Generator().manual_seed(self.seed)
        self.embedding = _orthogonal(self.ambient_dim, self.native_dim, gen, torch.float64)

    # native-space primitives, implemented by subclasses on (N, m) tensors
    def _param_sample(self, n: int, gen: torch.Generator) -> torch.Tensor:
        raise NotImplementedError

    def _point(self, u: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def _jacobian(self, u: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def _params(self, y: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def _geodesic_params(self, u: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    # public API on ambient points
    def embed(self, y: torch.Tensor) -> torch.Tensor:
        """(N, m) native points -> (N, D) ambient points."""
        return y @ self.embedding.T

    def sample(self, n: int, seed: int | None = None) -> torch.Tensor:
        """n points on the manifold (plus noise): (N, D) float64."""
        positive_int("n", n)
        gen = torch.Generator().manual_seed(self.seed + 1 if seed is None else seed)
        x = self.embed(self._point(self._param_sample(n, gen)))
        if self.noise > 0:
            x = x + self.noise * torch.randn(x.shape, generator=gen, dtype=x.dtype)
        return x

    def sample_params(self, n: int, seed: int) -> torch.Tensor:
        """n intrinsic parameter vectors (N, d), drawn as :meth:`sample` draws them."""
        return self._param_sample(n, torch.Generator().manual_seed(seed))

    def points(self, u: torch.Tensor) -> torch.Tensor:
        """Intrinsic parameters (N, d) -> ambient points (N, D)."""
        return self.embed(self._point(u))

    def project(self, x: torch.Tensor) -> torch.Tensor:
        """Closest point on the manifold of each ambient point: (N, D) -> (N, D)."""
        x = as_points("x", x, dim=self.ambient_dim, dtype=torch.float64)
        return self.embed(self._point(self._params(x @ self.embedding)))

    def distance(self, x: torch.Tensor) -> torch.Tensor:
        """Distance of each point to the manifold: (N, D) -> (N,)."""
        return (as_points("x", x, dim=self.ambient_dim) - self.project(x)).norm(dim=1)

    def tangent_basis(self, x: torch.Tensor) -> torch.Tensor:
        """Orthonormal tangent basis at the projection of each point: (N, D) -> (N, D, d)."""
        x = as_points("x", x, dim=self.ambient_dim, dtype=torch.float64)
        jac = self.embedding @ self._jacobian(self._params(x @ self.embedding))  # (N, D, d)
        q, _ = torch.linalg.qr(jac)
        return q

    def geodesic(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """Geodesic distance between the projections of paired points: (N, D), (N, D) -> (N,)."""
        x = as_points("x", x, dim=self.ambient_dim, dtype=torch.float64)
        y = as_points("y", y, dim=self.ambient_dim, dtype=torch.float64)
        if x.shape != y.shape:
            raise DimensionError(
                f"x and y must have the same shape; got {tuple(x.shape)} and {tuple(y.shape)}"
            )
        return self._geodesic_params(
            self._params(x @ self.embedding), self._params(y @ self.embedding)
        )


@dataclass
class Circle(Embedded):
    """Circle of radius ``radius`` (d = 1); geodesic = radius * angle."""

    radius: float = 1.0
    native_dim = 2
    manifold_dim = 1

    def __post_init__(self) -> None:
        positive("radius", self.radius)
        super().__post_init__()

    def _param_sample(self, n, gen):
        return 2 * math.pi * torch.rand(n, 1, generator=gen, dtype=torch.float64)

    def _point(self, u):
        return self.radius * torch.cat([u.cos(), u.sin()], 1)

    def _jacobian(self, u):
        return self.radius * torch.stack([-u.sin(), u.cos()], 1)  # (N, 2, 1)

    def _params(self, y):
        return torch.atan2(y[:, 1], y[:, 0])[:, None]

    def _geodesic_params(self, u, v):
        a = (u - v).abs()[:, 0] % (2 * math.pi)
        return self.radius * torch.minimum(a, 2 * math.pi - a)


@dataclass
class Helix(Embedded):
    """Helix (r cos t, r sin t, pitch t), t in [0, 2 pi turns], d = 1; geodesic |dt| hypot(r, p)."""

    radius: float = 1.0
    pitch: float = 0.3
    turns: float = 2.0
    native_dim = 3
    manifold_dim = 1

    def __post_init__(self) -> None:
        positive("radius", self.radius)
        positive("pitch", self.pitch)
        positive("turns", self.turns)
        super().__post_init__()

    def _param_sample(self, n, gen):
        return self.turns * 2 * math.pi * torch.rand(n, 1, generator=gen, dtype=torch.float64)

    def _point(self, u):
        t = u[:, 0]
        return torch.stack([self.radius * t.cos(), self.radius * t.sin(), self.pitch * t], 1)

    def _jacobian(self, u):
        t = u[:, 0]
        return torch.stack(
            [-self.radius * t.sin(), self.radius * t.cos(), torch.full_like(t, self.pitch)], 1
        )[..., None]

    def _params(self, y):
        # closest t: a dense grid over [0, T] then Newton refinement of the squared distance
        tmax = self.turns * 2 * math.pi
        grid = torch.linspace(0, tmax, int(200 * self.turns), dtype=y.dtype)
        pts = self._point(grid[:, None])
        t = grid[torch.cdist(y, pts).argmin(1)]
        for _ in range(30):
            p = self._point(t[:, None])
            dp = self._jacobian(t[:, None])[..., 0]
            ddp = torch.stack(
                [-self.radius * t.cos(), -self.radius * t.sin(), torch.zeros_like(t)], 1
            )
            g = ((p - y) * dp).sum(1)
            h = (dp * dp).sum(1) + ((p - y) * ddp).sum(1)
            t = (t - g / h.clamp_min(1e-12)).clamp(0, tmax)
        return t[:, None]

    def _geodesic_params(self, u, v):
        return (u - v).abs()[:, 0] * math.hypot(self.radius, self.pitch)


@dataclass
class Sphere(Embedded):
    """Sphere S^2 of radius ``radius`` (d = 2); geodesic = radius * angle."""

    radius: float = 1.0

    def __post_init__(self) -> None:
        positive("radius", self.radius)
        super().__post_init__()

    # for the sphere the "parameters" are unit vectors (N, 3)
    def _param_sample(self, n, gen):
        v = torch.randn(n, 3, generator=gen, dtype=torch.float64)
        return v / v.norm(dim=1, keepdim=True)

    def _point(self, u):
        return self.radius * u

    def _jacobian(self, u):
        # two tangent directions orthogonal to u
        helper = torch.where(
            u[:, :1].abs() < 0.9,
            torch.tensor([1.0, 0, 0], dtype=u.dtype),
            torch.tensor([0, 1.0, 0], dtype=u.dtype),
        )
        t1 = torch.linalg.cross(u, helper)
        t1 = t1 / t1.norm(dim=1, keepdim=True)
        t2 = torch.linalg.cross(u, t1)
        return torch.stack([t1, t2], -1)

    def _params(self, y):
        return y / y.norm(dim=1, keepdim=True).clamp_min(1e-300)

    def _geodesic_params(self, u, v):
        return self.radius * torch.acos((u * v).sum(1).clamp(-1, 1))


def _spiral_arclength(t: torch.Tensor) -> torch.Tensor:
    """Arc length of the planar spiral (t cos t, t sin t) from 0 to t."""
    return 0.5 * (t * torch.sqrt(1 + t * t) + torch.asinh(t))


@dataclass
class SwissRoll(Embedded):
    """Swiss roll (t cos t, h, t sin t), t in [t0, t1], h in [0, height] (d = 2).

    The roll is flat: geodesic = sqrt((s(t) - s(t'))^2 + (h - h')^2), s the spiral arc length.
    """

    t_min: float = 1.5 * math.pi
    t_max: float = 4.5 * math.pi
    height: float = 10.0

    def __post_init__(self) -> None:
        positive("t_min", self.t_min)
        positive("height", self.height)
        if self.t_max <= self.t_min:
            raise InvalidArgumentError(f"t_max must exceed t_min={self.t_min}; got {self.t_max}")
        super().__post_init__()

    def _param_sample(self, n, gen):
        # uniform in area: sample arc length uniformly, invert by Newton
        s0, s1 = _spiral_arclength(torch.tensor([self.t_min, self.t_max], dtype=torch.float64))
        s = s0 + (s1 - s0) * torch.rand(n, generator=gen, dtype=torch.float64)
        t = torch.sqrt(2 * s)  # initial guess
        for _ in range(50):
            t = t - (_spiral_arclength(t) - s) / torch.sqrt(1 + t * t)
        h = self.height * torch.rand(n, generator=gen, dtype=torch.float64)
        return torch.stack([t, h], 1)

    def _point(self, u):
        t, h = u[:, 0], u[:, 1]
        return torch.stack([t * t.cos(), h, t * t.sin()], 1)

    def _jacobian(self, u):
        t = u[:, 0]
        dt = torch.stack([t.cos() - t * t.sin(), torch.zeros_like(t), t.sin() + t * t.cos()], 1)
        dh = torch.stack([torch.zeros_like(t), torch.ones_like(t), torch.zeros_like(t)], 1)
        return torch.stack([dt, dh], -1)

    def _params(self, y):
        px, h, pz = y[:, 0], y[:, 1], y[:, 2]
        grid = torch.linspace(self.t_min, self.t_max, 2000, dtype=y.dtype)
        curve = torch.stack([grid * grid.cos(), grid * grid.sin()], 1)
        q = torch.stack([px, pz], 1)
        t = grid[torch.cdist(q, curve).argmin(1)]
        for _ in range(30):
            c, s = t.cos(), t.sin()
            p = torch.stack([t * c, t * s], 1)
            dp = torch.stack([c - t * s, s + t * c], 1)
            ddp = torch.stack([-2 * s - t * c, 2 * c - t * s], 1)
            g = ((p - q) * dp).sum(1)
            hh = (dp * dp).sum(1) + ((p - q) * ddp).sum(1)
            t = (t - g / hh.clamp_min(1e-12)).clamp(self.t_min, self.t_max)
        return torch.stack([t, h.clamp(0, self.height)], 1)

    def _geodesic_params(self, u, v):
        ds = _spiral_arclength(u[:, 0]) - _spiral_arclength(v[:, 0])
        return torch.hypot(ds, u[:, 1] - v[:, 1])


@dataclass
class Torus(Embedded):
    """Torus with tube radius r around a circle of radius R (d = 2).

    Geodesics have no closed form: :meth:`geodesic` relaxes a fine polyline of 257 points on
    the exact torus, started from the straight line in (u, v) with the shorter wrap in each
    angle; it is accurate to about 1e-4 relative for the distances used in tests.
    """

    major_radius: float = 2.0
    minor_radius: float = 0.7

    def __post_init__(self) -> None:
        positive("major_radius", self.major_radius)
        positive("minor_radius", self.minor_radius)
        super().__post_init__()

    def _param_sample(self, n, gen):
        # uniform in area: rejection on v with density (R + r cos v)
        out = torch.empty(0, 2, dtype=torch.float64)
        big, small = self.major_radius, self.minor_radius
        while len(out) < n:
            u = 2 * math.pi * torch.rand(2 * n, generator=gen, dtype=torch.float64)
            v = 2 * math.pi * torch.rand(2 * n, generator=gen, dtype=torch.float64)
            keep = torch.rand(2 * n, generator=gen, dtype=torch.float64) < (
                big + small * v.cos()
            ) / (big + small)
            out = torch.cat([out, torch.stack([u, v], 1)[keep]])
        return out[:n]

    def _point(self, uv):
        u, v = uv[:, 0], uv[:, 1]
        ring = self.major_radius + self.minor_radius * v.cos()
        return torch.stack([ring * u.cos(), ring * u.sin(), self.minor_radius * v.sin()], 1)

    def _jacobian(self, uv):
        u, v = uv[:, 0], uv[:, 1]
        ring = self.major_radius + self.minor_radius * v.cos()
        du = torch.stack([-ring * u.sin(), ring * u.cos(), torch.zeros_like(u)], 1)
        dv = torch.stack(
            [
                -self.minor_radius * v.sin() * u.cos(),
                -self.minor_radius * v.sin() * u.sin(),
                self.minor_radius * v.cos(),
            ],
            1,
        )
        return torch.stack([du, dv], -1)

    def _params(self, y):
        u = torch.atan2(y[:, 1], y[:, 0])
        rho = torch.hypot(y[:, 0], y[:, 1])
        v = torch.atan2(y[:, 2], rho - self.major_radius)
        return torch.stack([u, v], 1)

    def _geodesic_params(self, a, b):
        wrap = lambda t: (t + math.pi) % (2 * math.pi) - math.pi  # noqa: E731
        diff = torch.stack([wrap(b[:, 0] - a[:, 0]), wrap(b[:, 1] - a[:, 1])], 1)
        s = torch.linspace(0, 1, 257, dtype=a.dtype)
        path = self._point(
            (a[:, None, :] + s[None, :, None] * diff[:, None, :]).reshape(-1, 2)
        ).reshape(len(a), -1, 3)
        for _ in range(3000):
            g = 2 * path[:, 1:-1] - path[:, :-2] - path[:, 2:]
            inner = path[:, 1:-1] - 0.45 * g
            path = torch.cat(
                [
                    path[:, :1],
                    self._point(self._params(inner.reshape(-1, 3))).reshape(inner.shape),
                    path[:, -1:],
                ],
                1,
            )
        return (path[:, 1:] - path[:, :-1]).norm(dim=-1).sum(1)


__all__ = ["Embedded", "Circle", "Helix", "Sphere", "SwissRoll", "Torus"]
