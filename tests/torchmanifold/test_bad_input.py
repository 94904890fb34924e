"""Every bad input raises a TorchManifoldError subclass whose message names the value."""

import math

import pytest
import torch

from torchmanifold import (
    DimensionError,
    InsufficientDataError,
    InvalidArgumentError,
    LSMLConfig,
    Projection,
    ProjectionConfig,
    Snake,
    SnakeConfig,
    TorchManifoldError,
    fit_lsml,
)
from torchmanifold.datasets import Sphere


def _cloud(n=50, dim=5):
    return Sphere(dim, seed=0).sample(n, seed=1)


def test_nan_in_data():
    x = _cloud()
    x[3, 2] = float("nan")
    with pytest.raises(
        InvalidArgumentError, match=r"data contains NaN or inf, first at index \(3, 2\)"
    ):
        fit_lsml(x)


def test_inf_in_trajectory():
    t = _cloud()
    t[0, 0] = math.inf
    with pytest.raises(InvalidArgumentError, match=r"data\[1\] contains NaN or inf"):
        fit_lsml([_cloud(), t])


def test_fewer_points_than_neighbours():
    with pytest.raises(InsufficientDataError, match="n_neighbours=8; got N=5"):
        fit_lsml(_cloud(5))


def test_d_not_below_D():
    with pytest.raises(DimensionError, match="d=5 must be < D=5"):
        fit_lsml(_cloud(), LSMLConfig(manifold_dim=5))


def test_trajectory_dimension_mismatch():
    with pytest.raises(DimensionError, match=r"same D; got D values \[4, 5\]"):
        fit_lsml([_cloud(), _cloud(dim=4)])


def test_data_must_be_2d():
    with pytest.raises(DimensionError, match=r"shape \(N, D\); got shape \(50,\)"):
        fit_lsml(torch.zeros(50))


def test_query_dimension_mismatch(sphere_model):
    with pytest.raises(DimensionError, match=r"D=10 columns.*got shape \(2, 3\)"):
        sphere_model(torch.zeros(2, 3))


def test_nan_query(sphere_model):
    x = torch.zeros(2, 10)
    x[1, 4] = float("nan")
    with pytest.raises(InvalidArgumentError, match=r"x contains NaN"):
        Projection(sphere_model)(x)


def test_snake_shape_mismatch(sphere_model):
    with pytest.raises(DimensionError, match="same shape"):
        Snake(sphere_model)(torch.zeros(2, 10), torch.zeros(3, 10))


def test_non_positive_step(sphere_model):
    a = sphere_model.anchors[:2]
    with pytest.raises(InvalidArgumentError, match=r"dx must be a finite number > 0; got -0.1"):
        Snake(sphere_model).step(a, a, -0.1)


@pytest.mark.parametrize(
    "make, pattern",
    [
        (lambda: LSMLConfig(width_scale=0.0), r"width_scale must be a finite number > 0; got 0.0"),
        (lambda: LSMLConfig(width_scale=-1.0), r"width_scale .* got -1.0"),
        (lambda: LSMLConfig(manifold_dim=0), r"manifold_dim must be an integer >= 1; got 0"),
        (
            lambda: LSMLConfig(theta_solver="sgd"),
            r"theta_solver must be one of \('adam', 'ridge'\); got 'sgd'",
        ),
        (lambda: LSMLConfig(holdout=1.0), r"holdout must be in \[0, 1\); got 1.0"),
        (lambda: LSMLConfig(lam_eps=float("nan")), r"lam_eps must be a finite number > 0; got nan"),
        (
            lambda: ProjectionConfig(step_size=0.0),
            r"step_size must be a finite number > 0; got 0.0",
        ),
        (lambda: ProjectionConfig(step_size=1.5), r"step_size must be in \[0, 1\]; got 1.5"),
        (
            lambda: ProjectionConfig(max_step=-1.0),
            r"max_step must be a finite number > 0; got -1.0",
        ),
        (
            lambda: SnakeConfig(step_size=0.5),
            r"step_size must be in \(0, 0.5\) for a stable snake; got 0.5",
        ),
        (lambda: SnakeConfig(n_points=1), r"n_points must be an integer >= 2; got 1"),
    ],
)
def test_bad_config_values(make, pattern):
    with pytest.raises(InvalidArgumentError, match=pattern):
        make()


def test_all_errors_share_the_base_class():
    for cls in (InvalidArgumentError, DimensionError, InsufficientDataError):
        assert issubclass(cls, TorchManifoldError)


def test_coincident_points_rejected():
    x = torch.ones(30, 5)
    with pytest.raises(InsufficientDataError, match="data has 1 distinct point"):
        fit_lsml(x)


def test_duplicated_points_give_distinct_centres():
    """Coincident data points collapse to one centre; training still works."""
    x = _cloud(40)
    model, _ = fit_lsml(
        torch.cat([x, x, x]), LSMLConfig(n_centres=60, n_iter=3, n_restarts=1, n_neighbours=4)
    )
    assert model.n_centres <= 40
    assert len(torch.unique(model.centres, dim=0)) == model.n_centres


def test_two_distinct_points_rejected():
    """Two points, each repeated, once trained into a model with train_error = nan."""
    x = _cloud(2).repeat(20, 1)
    with pytest.raises(
        InsufficientDataError, match=r"data has 2 distinct point\(s\); need at least .* = 4"
    ):
        fit_lsml(x, LSMLConfig(n_iter=2, n_restarts=1))


def test_only_coincident_neighbours_rejected():
    """Enough distinct points, but each repeated more often than n_neighbours: every neighbour
    pair has zero length, which once gave train_error = nan."""
    x = _cloud(6).repeat(10, 1)
    with pytest.raises(InsufficientDataError, match=r"every training neighbour pair joins coinc"):
        fit_lsml(x, LSMLConfig(n_centres=5, n_iter=2, n_restarts=1))


def test_input_that_requires_grad_is_detached():
    x = _cloud(60)
    cfg = LSMLConfig(n_centres=8, n_iter=2, n_restarts=1)
    m1, _ = fit_lsml(x.clone().requires_grad_(True), cfg)
    m2, _ = fit_lsml(x, cfg)
    assert torch.equal(m1.theta, m2.theta)
    assert not m1.anchors.requires_grad


@pytest.mark.parametrize("dtype", [torch.float16, torch.bfloat16, torch.int64, torch.complex128])
def test_unsupported_training_dtype_rejected(dtype):
    with pytest.raises(
        InvalidArgumentError, match=rf"dtype must be torch.float32 or torch.float64; got {dtype}"
    ):
        fit_lsml(_cloud(), dtype=dtype)


def test_complex_data_rejected():
    x = _cloud().to(torch.complex128) * (1 + 1j)
    with pytest.raises(InvalidArgumentError, match="data must be real; got complex dtype"):
        fit_lsml(x)


def test_complex_query_rejected(sphere_model):
    with pytest.raises(InvalidArgumentError, match="x must be real; got complex"):
        sphere_model(torch.zeros(2, 10, dtype=torch.complex128))


def test_non_numeric_data_rejected():
    with pytest.raises(
        InvalidArgumentError, match=r"data must be a real \(N, D\) array; got object"
    ):
        fit_lsml(object())


def test_query_overflowing_the_model_dtype_rejected():
    """1e300 is finite in float64 and inf in a float32 model: caught after the conversion."""
    x = _cloud(60)
    model, _ = fit_lsml(x, LSMLConfig(n_centres=8, n_iter=1, n_restarts=1), dtype=torch.float32)
    q = torch.zeros(1, 5, dtype=torch.float64)
    q[0, 1] = 1e300
    with pytest.raises(
        InvalidArgumentError, match=r"x contains NaN or inf, first at index \(0, 1\)"
    ):
        model(q)


@pytest.mark.parametrize("seed", [2**63, 2**64, -1])
def test_seed_out_of_range(seed):
    with pytest.raises(
        InvalidArgumentError, match=rf"seed must be an integer in \[0, 2\*\*63\); got {seed}"
    ):
        LSMLConfig(seed=seed)


def test_largest_seed_trains():
    model, _ = fit_lsml(_cloud(60), LSMLConfig(n_centres=8, n_iter=1, n_restarts=1, seed=2**63 - 1))
    assert torch.isfinite(model.theta).all()
