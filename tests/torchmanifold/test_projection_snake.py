"""Projection and snakes: batched equals looped, idempotence, true lengths, steps, nearest nodes."""

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from torchmanifold import Projection, Snake, SnakeConfig
from torchmanifold.evaluation import geodesic_pairs, normal_offsets
from torchmanifold.testing import (
    assert_close,
    check_batched_matches_loop,
    check_snake_not_shorter_than_chord,
)


def test_projection_batched_equals_loop(sphere, sphere_model):
    x = normal_offsets(sphere, sphere.sample(12, seed=3), 0.1, seed=4)
    proj = Projection(sphere_model)
    check_batched_matches_loop(lambda t: proj(t).points, x, atol=1e-12)


def test_projection_idempotent(sphere, sphere_model):
    """Project off-manifold points, then their projections from the nearest anchors (not from
    themselves, where a projection that does nothing would pass): both land on the true
    nearest point. See test_ground_truth.py for the float32 runs."""
    x = normal_offsets(sphere, sphere.sample(50, seed=3), 0.1, seed=4)
    proj = Projection(sphere_model)
    p = proj(x).points
    assert_close(proj(p).points, p, atol=5e-3 * sphere_model.neighbour_scale)
    assert_close(p, sphere.project(x), atol=1e-2, msg="not the true nearest point:")


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 0.3))
def test_projected_point_is_fixed_point(sphere, sphere_model, seed, dist):
    """Property: a converged projection, projected again from itself, stays where it is: its
    tangential residual is zero there, so the stopping test holds before any step. (From the
    nearest training point instead it may land elsewhere by more than rounding: the learned
    tangent field is not integrable, and how far depends on the code path's last bits.)"""
    x = normal_offsets(sphere, sphere.sample(4, seed=seed), dist, seed=seed + 1)
    proj = Projection(sphere_model)
    p = proj(x)
    ok = p.converged
    again = proj(p.points[ok], start=p.points[ok])
    assert bool(again.converged.all()) and not bool(again.iterations.any())
    assert torch.equal(again.points, p.points[ok])


def test_projection_converges_almost_everywhere_at_025(sphere, sphere_model):
    """0.25 off (4 neighbour scales): at most a few points stall at defects of the learned field,
    and they are reported as not converged rather than returned as if projected."""
    x = normal_offsets(sphere, sphere.sample(2000, seed=5), 0.25, seed=6)
    p = Projection(sphere_model)(x)
    assert float(p.converged.double().mean()) >= 0.99
    assert float(sphere.distance(p.points[p.converged]).quantile(0.95)) < 0.01


def test_projection_far_off_manifold_still_lands_near_it(sphere, sphere_model):
    x = 3.0 * sphere.sample(20, seed=8)  # radius 3, two radii off the unit sphere
    res = Projection(sphere_model)(x)
    assert bool(res.converged.all())
    assert float(sphere.distance(res.points).max()) < 0.05


def test_projection_reports_iterations_and_residuals(sphere, sphere_model):
    res = Projection(sphere_model)(normal_offsets(sphere, sphere.sample(10, seed=3), 0.1, seed=4))
    assert res.iterations.dtype == torch.long and bool((res.iterations > 0).all())
    cfg = Projection(sphere_model).config
    bound = cfg.tol * sphere_model.neighbour_scale + cfg.rtol * res.distance
    assert bool((res.residual <= bound).all())
    assert bool(res.converged.all())
    assert res.distance.shape == (10,)


def test_snake_batched_equals_loop(sphere, sphere_model):
    a, b = geodesic_pairs(sphere, 6, seed=1, lo=0.3, hi=1.2)
    snake = Snake(sphere_model, SnakeConfig(rtol=1e-300, n_iter=30))  # fixed iteration count
    check_batched_matches_loop(lambda u, v: snake(u, v).lengths, a, b, atol=1e-12)


def test_snake_no_shorter_than_chord(sphere, sphere_model):
    a, b = geodesic_pairs(sphere, 40, seed=2, lo=0.1, hi=1.5)
    snake = Snake(sphere_model)
    check_snake_not_shorter_than_chord(snake, a, b)
    # the chord bound is only the triangle inequality: the length is the great circle's
    truth = sphere.geodesic(a, b)
    assert_close(snake(a, b).lengths / truth, torch.ones(40), atol=5e-3, msg="length / truth:")


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_snake_length_is_the_geodesic_property(sphere, sphere_model, seed):
    """Property: snakes between random points under 1.4 apart have the great-circle length."""
    a, b = sphere.sample(3, seed=seed), sphere.sample(3, seed=seed + 1)
    close = (a - b).norm(dim=1) < 1.4
    if bool(close.any()):
        a, b = a[close], b[close]
        check_snake_not_shorter_than_chord(Snake(sphere_model), a, b)
        rel = Snake(sphere_model)(a, b).lengths / sphere.geodesic(a, b)
        assert_close(rel, torch.ones_like(rel), atol=1e-2, msg="length / truth:")


def test_zero_length_snake(sphere, sphere_model):
    a = sphere.sample(3, seed=5)
    res = Snake(sphere_model)(a, a)
    assert_close(res.lengths, torch.zeros(3), atol=1e-9)
    assert bool(torch.isfinite(res.paths).all())


def test_snake_endpoints_fixed(sphere, sphere_model):
    a, b = geodesic_pairs(sphere, 5, seed=1, lo=0.3, hi=1.2)
    res = Snake(sphere_model)(a, b)
    assert torch.equal(res.paths[:, 0], a) and torch.equal(res.paths[:, -1], b)


def test_snake_interior_on_manifold(sphere, sphere_model):
    a, b = geodesic_pairs(sphere, 10, seed=1, lo=math.radians(20), hi=math.radians(90))
    res = Snake(sphere_model)(a, b)
    off = sphere.distance(res.paths.reshape(-1, 10))
    assert float(off.max()) < 0.01


def test_step_travels_dx_along_the_geodesic(sphere, sphere_model):
    a, b = geodesic_pairs(sphere, 8, seed=3, lo=0.5, hi=1.0)
    snake = Snake(sphere_model)
    st_ = snake.step(a, b, 0.2)
    assert not bool(st_.reached.any())
    assert_close(st_.travelled, torch.full((8,), 0.2), atol=1e-12)
    assert_close(sphere.geodesic(a, st_.points), torch.full((8,), 0.2), atol=5e-3)
    # the remaining way is the rest of the geodesic
    assert_close(sphere.geodesic(st_.points, b) + 0.2, sphere.geodesic(a, b), atol=5e-3)


def test_step_longer_than_geodesic_reaches_target(sphere, sphere_model):
    a, b = geodesic_pairs(sphere, 4, seed=3, lo=0.1, hi=0.2)
    st_ = Snake(sphere_model).step(a, b, 1.0)
    assert bool(st_.reached.all())
    assert torch.equal(st_.points, b)


def test_nearest_matches_exhaustive_mostly(sphere, sphere_model):
    """The Euclidean pre-filter's miss rate against the exhaustive query, on this sphere."""
    nodes = sphere.sample(200, seed=10)
    q = sphere.sample(60, seed=11)
    snake = Snake(sphere_model)
    fast = snake.nearest(q, nodes)
    full = snake.nearest(q, nodes, n_candidates=0)
    misses = (fast.index != full.index) & (fast.distance > full.distance * (1 + 1e-6))
    assert float(misses.double().mean()) <= 0.05
    assert bool((fast.distance >= full.distance - 1e-9).all())


def test_nearest_exhaustive_finds_true_geodesic_nearest(sphere, sphere_model):
    nodes = sphere.sample(50, seed=12)
    q = sphere.sample(10, seed=13)
    res = Snake(sphere_model).nearest(q, nodes, n_candidates=0)
    truth = torch.stack([sphere.geodesic(qq.expand(50, -1), nodes).argmin() for qq in q])
    assert float((res.index == truth).double().mean()) >= 0.9


@pytest.mark.parametrize("n_points", [2, 3, 8])
def test_short_snakes_work(sphere, sphere_model, n_points):
    a, b = geodesic_pairs(sphere, 3, seed=4, lo=0.2, hi=0.4)
    res = Snake(sphere_model, SnakeConfig(n_points=n_points))(a, b)
    assert res.paths.shape == (3, n_points, 10)
    assert bool((res.lengths >= (b - a).norm(dim=1) * (1 - 1e-12)).all())
