"""Synthetic manifolds' ground truth, and sampling novel points on a learned manifold."""

import math

import pytest
import torch

from torchmanifold import sample_projected, tangent_walk
from torchmanifold.datasets import Circle, Helix, Sphere, SwissRoll, Torus
from torchmanifold.testing import assert_close

ALL = [
    Circle(6, seed=1),
    Helix(6, seed=1),
    Sphere(6, seed=1),
    SwissRoll(6, seed=1),
    Torus(6, seed=1),
]


@pytest.mark.parametrize("ds", ALL, ids=lambda d: type(d).__name__)
def test_samples_lie_on_manifold(ds):
    x = ds.sample(200, seed=3)
    assert_close(ds.distance(x), torch.zeros(200), atol=1e-9)


@pytest.mark.parametrize("ds", ALL, ids=lambda d: type(d).__name__)
def test_projection_is_idempotent_and_closest(ds):
    x = ds.sample(100, seed=3) + 0.05 * torch.randn(
        100, 6, generator=torch.Generator().manual_seed(4)
    )
    p = ds.project(x)
    assert_close(ds.project(p), p, atol=1e-9)
    # the residual is normal to the tangent space
    q = ds.tangent_basis(p)
    assert_close(
        (q.transpose(1, 2) @ (x - p)[..., None]).abs().amax((1, 2)), torch.zeros(100), atol=1e-7
    )


@pytest.mark.parametrize("ds", ALL, ids=lambda d: type(d).__name__)
def test_tangent_basis_orthonormal(ds):
    q = ds.tangent_basis(ds.sample(50, seed=3))
    eye = torch.eye(ds.manifold_dim).expand(50, -1, -1)
    assert_close(q.transpose(1, 2) @ q, eye, atol=1e-12)


@pytest.mark.parametrize("ds", ALL, ids=lambda d: type(d).__name__)
def test_geodesic_no_shorter_than_chord(ds):
    a, b = ds.sample(100, seed=3), ds.sample(100, seed=4)
    assert bool((ds.geodesic(a, b) >= (a - b).norm(dim=1) - 1e-9).all())


def test_sphere_geodesic_known_value():
    ds = Sphere(3, seed=0, radius=2.0)
    a = ds.embed(torch.tensor([[1.0, 0, 0]]) * 2)
    b = ds.embed(torch.tensor([[0, 1.0, 0]]) * 2)
    assert_close(ds.geodesic(a, b), torch.tensor([math.pi]), atol=1e-12)


def test_torus_geodesic_around_tube():
    """Half way around the tube at the outer equator: geodesic = pi r on the tube circle."""
    ds = Torus(3, seed=0, major_radius=2.0, minor_radius=0.5)
    a = ds.points(torch.tensor([[0.0, 0.0]]))
    b = ds.points(torch.tensor([[0.0, 0.5 * math.pi]]))
    assert_close(ds.geodesic(a, b), torch.tensor([0.25 * math.pi]), atol=1e-4)


def test_swiss_roll_geodesic_along_height():
    ds = SwissRoll(3, seed=0)
    a = ds.points(torch.tensor([[6.0, 1.0]]))
    b = ds.points(torch.tensor([[6.0, 4.0]]))
    assert_close(ds.geodesic(a, b), torch.tensor([3.0]), atol=1e-9)


def test_noise_is_applied():
    x = Sphere(6, seed=1, noise=0.01).sample(500, seed=3)
    d = Sphere(6, seed=1).distance(x)
    assert 0.002 < float(d.mean()) < 0.03


def test_sample_projected_lands_on_manifold(sphere, sphere_model):
    res = sample_projected(sphere_model, 200, torch.Generator().manual_seed(0))
    assert float(res.converged.double().mean()) > 0.95
    assert float(sphere.distance(res.points[res.converged]).quantile(0.95)) < 0.02


def test_sample_projected_is_seeded(sphere_model):
    a = sample_projected(sphere_model, 20, torch.Generator().manual_seed(5)).points
    b = sample_projected(sphere_model, 20, torch.Generator().manual_seed(5)).points
    assert torch.equal(a, b)


def test_tangent_walk_stays_near_manifold(sphere, sphere_model):
    start = sphere.sample(10, seed=2)
    walk = tangent_walk(sphere_model, start, 50, 0.01, torch.Generator().manual_seed(0))
    assert walk.shape == (10, 51, 10)
    assert float(sphere.distance(walk.reshape(-1, 10)).max()) < 0.01
    assert float((walk[:, -1] - walk[:, 0]).norm(dim=1).mean()) > 0.02
