"""Projection, snakes and steps against the true sphere; float32 models; batch-size independence.

Each test here fails on a known broken variant: a projection that returns its start, a snake
that zig-zags or stays on the chord, a step that covers a fraction of dx, and an
orthonormalisation whose result depends on the batch size (NaN for float32 batches over 512).
"""

import math

import pytest
import torch

from torchmanifold import Projection, Snake, orthonormalize, walk
from torchmanifold.compiled import CompiledManifold
from torchmanifold.evaluation import geodesic_pairs, normal_offsets
from torchmanifold.exceptions import DimensionError
from torchmanifold.sampling import sample_on_manifold
from torchmanifold.testing import assert_close


@pytest.fixture(scope="module")
def sphere_model32(sphere_model):
    m = type(sphere_model)(10, 2, sphere_model.n_centres, len(sphere_model.anchors))
    m.load_state_dict(sphere_model.state_dict())
    return m.float()


# -- projection --------------------------------------------------------------------------------
@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_projection_lands_on_the_true_nearest_point(sphere, sphere_model, sphere_model32, dtype):
    """From points 0.1 off the sphere: the projection is the true nearest point to within the
    model's accuracy (the nearest anchor, where a do-nothing projection stays, is ~0.05 off)."""
    model = sphere_model if dtype == torch.float64 else sphere_model32
    x = normal_offsets(sphere, sphere.sample(200, seed=3), 0.1, seed=4)
    res = Projection(model)(x.to(dtype))
    assert res.points.dtype == dtype and bool(res.converged.all())
    err = (res.points.double() - sphere.project(x)).norm(dim=1)
    assert float(err.median()) < 2e-3 and float(err.max()) < 1e-2, (
        f"median {float(err.median()):.3g}, max {float(err.max()):.3g}"
    )


def test_projection_idempotent_from_anchor_starts(sphere, sphere_model):
    """Project off-manifold points, then project the results again from their nearest anchors
    (not from themselves): they stay, and they did move off their starts the first time."""
    x = normal_offsets(sphere, sphere.sample(50, seed=3), 0.1, seed=4)
    proj = Projection(sphere_model)
    p = proj(x)
    again = proj(p.points)  # default start: the nearest training point
    scale = sphere_model.neighbour_scale
    assert_close(again.points, p.points, atol=5e-3 * scale, msg="not idempotent:")
    start = sphere_model.anchors[sphere_model.nearest_anchor(x)]
    moved = (p.points - start).norm(dim=1)
    assert float(moved.median()) > 0.2 * scale, f"projection barely moved: {moved.median():.3g}"
    assert float((x - p.points).norm(dim=1).min()) > 0.09  # it did leave x for the manifold


def test_float32_projection_matches_float64(sphere, sphere_model, sphere_model32):
    x = normal_offsets(sphere, sphere.sample(100, seed=5), 0.1, seed=6)
    p64 = Projection(sphere_model)(x)
    p32 = Projection(sphere_model32)(x.float())
    assert bool(p32.converged.all())
    assert_close(p32.points.double(), p64.points, atol=1e-4, msg="float32 vs float64:")


# -- orthonormal bases: batch-size independence and float32 ------------------------------------
def test_float32_basis_far_away_is_finite_at_every_batch_size(sphere, sphere_model32):
    """Far from the data the RBF features underflow to 0 and H = 0: the basis is zero, not NaN,
    at B=1000 as at B=500 (the old Gram-Schmidt path for B > 512 divided 0 by a float32 0)."""
    far = (100 * sphere.sample(1000, seed=9)).float()
    q1000 = sphere_model32.tangent_basis(far)
    q500 = sphere_model32.tangent_basis(far[:500])
    assert bool(torch.isfinite(q1000).all()), f"{int(q1000.isnan().any((1, 2)).sum())} NaN bases"
    assert torch.equal(q1000[:500], q500)


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_basis_does_not_depend_on_batch_size(sphere, sphere_model, sphere_model32, dtype):
    """Bit for bit at one thread (the pinned numerics' count): with more, MKL splits a product's
    sums by the thread count and the batch size, so only the tolerance below holds."""
    model = sphere_model if dtype == torch.float64 else sphere_model32
    x = normal_offsets(sphere, sphere.sample(1000, seed=9), 0.05, seed=10).to(dtype)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        big = model.tangent_basis(x)
        assert torch.equal(big[:500], model.tangent_basis(x[:500]))
    finally:
        torch.set_num_threads(threads)
    loop = torch.cat([model.tangent_basis(x[i : i + 1]) for i in range(0, 1000, 7)])
    tol = 1e-12 if dtype == torch.float64 else 1e-4  # B=1 runs a matrix-vector product
    assert_close(big[::7], loop, atol=tol, msg="batch vs one at a time:")
    eye = torch.eye(2, dtype=dtype).expand(len(x), 2, 2)
    assert_close(big.transpose(1, 2) @ big, eye, atol=10 * torch.finfo(dtype).eps)


def test_orthonormalize_degenerate_column_is_zero_at_every_batch_size():
    h = torch.randn(1000, 10, 2, dtype=torch.float64)
    h[::3, :, 1] = 2.0 * h[::3, :, 0]  # rank 1
    for b in (1, 600, 1000):
        q = orthonormalize(h[:b])
        assert bool(torch.isfinite(q).all())
        assert float(q[::3, :, 1].abs().max()) == 0.0
        assert_close(q[1::3].norm(dim=1), torch.ones_like(q[1::3, 0]), atol=1e-12)


# -- snakes against true geodesics -------------------------------------------------------------
@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_snake_lengths_equal_great_circle_lengths(sphere, sphere_model, sphere_model32, dtype):
    """Snakes between points 0.6-1.5 rad apart have the great circle's length to 0.5 %, where
    the chord is 1.5-9 % shorter and a zig-zag is longer."""
    model = sphere_model if dtype == torch.float64 else sphere_model32
    a, b = geodesic_pairs(sphere, 30, seed=2, lo=0.6, hi=1.5)
    res = Snake(model)(a.to(dtype), b.to(dtype))
    truth = sphere.geodesic(a, b)
    rel = (res.lengths.double() - truth) / truth
    assert float(rel.abs().max()) < 5e-3, f"max relative error {float(rel.abs().max()):.3g}"
    # and the snake runs along the great circle: each point is on the sphere, between a and b
    pts = res.paths.double()
    along = sphere.geodesic(a[:, None].expand_as(pts).reshape(-1, 10), pts.reshape(-1, 10))
    rest = sphere.geodesic(pts.reshape(-1, 10), b[:, None].expand_as(pts).reshape(-1, 10))
    detour = (along + rest).reshape(30, -1) - truth[:, None]
    assert float(detour.abs().max()) < 1e-2, f"max detour {float(detour.abs().max()):.3g}"


# -- the mRRT step: nearest vertex, then walk dx along the geodesic ----------------------------
def test_mrrt_step_covers_dx_along_the_geodesic(sphere, sphere_model):
    nodes = sphere.sample(40, seed=20)
    q = sphere.sample(12, seed=21)
    snake, dx = Snake(sphere_model), 0.15
    near = snake.nearest(q, nodes)
    far = near.distance > dx
    assert int(far.sum()) >= 8
    step = walk(near.paths, dx)
    v = nodes[near.index]
    assert_close(
        sphere.geodesic(v[far], step.points[far]),
        torch.full((int(far.sum()),), dx),
        atol=2e-3,
        msg="step length:",
    )
    # on the geodesic toward the query: what is left is the rest of the way
    left = sphere.geodesic(step.points[far], q[far]) + dx
    assert_close(left, sphere.geodesic(v[far], q[far]), atol=3e-3, msg="off the geodesic:")
    assert float(sphere.distance(step.points).max()) < 1e-2


def test_walk_one_point_path_returns_the_point():
    p = torch.randn(3, 1, 4, dtype=torch.float64)
    res = walk(p, 0.5)
    assert torch.equal(res.points, p[:, 0]) and bool(res.reached.all())
    assert float(res.travelled.abs().max()) == 0.0 and float(res.lengths.abs().max()) == 0.0
    with pytest.raises(DimensionError, match="T >= 1"):
        walk(torch.zeros(2, 0, 4), 0.5)


def test_walk_interpolates_along_segments():
    path = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]]], dtype=torch.float64)
    assert_close(walk(path, 0.25).points, torch.tensor([[0.25, 0.0]], dtype=torch.float64))
    assert_close(walk(path, 1.5).points, torch.tensor([[1.0, 0.5]], dtype=torch.float64))
    res = walk(path, 5.0)
    assert bool(res.reached[0]) and torch.equal(res.points, path[:, -1])


# -- on-manifold sampling ----------------------------------------------------------------------
def test_sample_on_manifold_is_on_the_manifold_near_the_data(sphere, sphere_model):
    gen = torch.Generator().manual_seed(0)
    res = sample_on_manifold(sphere_model, 400, gen, tangent_scale=3.0)
    assert res.points.shape == (400, 10)
    assert float(res.converged.double().mean()) >= 0.98
    off = sphere.distance(res.points[res.converged])
    # unprojected, anchors moved 3 neighbour scales along tangents are ~0.02 off the sphere
    assert float(off.median()) < 2e-3, f"median distance to the sphere {float(off.median()):.3g}"
    d = torch.cdist(res.points, sphere_model.anchors).min(1).values
    assert float(d.max()) < 8 * 3.0 * sphere_model.neighbour_scale
    again = sample_on_manifold(sphere_model, 400, torch.Generator().manual_seed(0), 3.0)
    assert torch.equal(again.points, res.points)
    # spread: not collapsed onto the anchors
    assert float(d.median()) > 0.5 * sphere_model.neighbour_scale


def test_sample_on_manifold_zero_noise_returns_anchors(sphere_model):
    res = sample_on_manifold(sphere_model, 10, torch.Generator().manual_seed(1), 0.0)
    d = torch.cdist(res.points, sphere_model.anchors).min(1).values
    assert float(d.max()) < 1e-3 * sphere_model.neighbour_scale
    assert math.isfinite(float(res.residual.max()))


@pytest.mark.skipif(not CompiledManifold.available(), reason="numba not installed")
def test_compiled_mrrt_step_covers_dx_along_the_geodesic(sphere, sphere_model):
    """The compiled path's GEODESIC_D + STEP on the true sphere, as the torch path's above."""
    cm = CompiledManifold(sphere_model)
    nodes, q, dx = sphere.sample(40, seed=20), sphere.sample(12, seed=21), 0.15
    n_far = 0
    for k in range(12):
        i, length, path = cm.nearest(q[k].numpy(), nodes.numpy())
        if length <= dx:
            continue
        n_far += 1
        p = torch.from_numpy(cm.walk(path, dx))[None]
        v, t = nodes[i][None], q[k][None]
        assert abs(float(sphere.geodesic(v, p)[0]) - dx) < 2e-3
        assert abs(float(sphere.geodesic(p, t)[0]) + dx - float(sphere.geodesic(v, t)[0])) < 3e-3
    assert n_far >= 8
