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
