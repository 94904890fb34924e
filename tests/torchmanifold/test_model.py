"""The model: its stored training graph, queries moved to its device and dtype, float32 use."""

import copy

import pytest
import torch

from torchmanifold import LSML, Chart, LSMLConfig, fit_lsml
from torchmanifold.datasets import Sphere, SwissRoll
from torchmanifold.graph import neighbour_pairs
from torchmanifold.linalg import principal_angle_sin2


def test_model_keeps_its_training_graph():
    x = Sphere(5, seed=0).sample(80, seed=1)
    cfg = LSMLConfig(n_centres=8, n_iter=1, n_restarts=1, n_neighbours=5, cross_neighbours=0)
    model, _ = fit_lsml(x, cfg)
    assert (model.n_neighbours, model.cross_neighbours) == (5, 0)
    assert "graph=(k=5, cross=0)" in repr(model)


def test_chart_uses_the_training_graph():
    """A model trained with k=5: its chart's graph is the k=5 graph, not the old default k=8."""
    x = SwissRoll(10, seed=0).sample(150, seed=1)
    model, _ = fit_lsml(x, LSMLConfig(n_centres=10, n_iter=2, n_restarts=1, n_neighbours=5))
    chart = Chart(model, x)
    assert chart.n_neighbours == 5
    explicit = Chart(model, x, n_neighbours=5, cross_neighbours=2)
    assert torch.equal(chart.geodesics, explicit.geodesics)
    assert not torch.equal(chart.geodesics, Chart(model, x, n_neighbours=8).geodesics)


def test_training_graph_is_the_stored_one():
    """The pairs fit_lsml trained on are the graph the model reports (held-out ones included)."""
    x = Sphere(5, seed=0).sample(80, seed=1)
    cfg = LSMLConfig(n_centres=8, n_iter=1, n_restarts=1, n_neighbours=5, holdout=0.0)
    model, rep = fit_lsml(x, cfg)
    pairs, _ = neighbour_pairs(
        x / model.neighbour_scale, torch.zeros(80, dtype=torch.long), model.n_neighbours, 2, False
    )
    assert rep.n_pairs == len(pairs)


def test_constructor_validates_graph_settings():
    from torchmanifold import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match="n_neighbours must be an integer >= 1; got 0"):
        LSML(3, 1, 4, 10, n_neighbours=0)


@pytest.fixture(scope="module")
def small_model():
    x = Sphere(5, seed=0).sample(100, seed=1)
    model, _ = fit_lsml(x, LSMLConfig(n_centres=10, n_iter=3, n_restarts=1))
    return x, model


def test_query_converted_to_the_model_dtype(small_model):
    x, model = small_model
    m32 = copy.deepcopy(model).to(torch.float32)
    h = m32(x[:4])  # float64 query, float32 model
    assert h.dtype == torch.float32
    diff = float((h.double() - model(x[:4])).detach().abs().max())
    assert diff < 1e-5 * float(model(x[:4]).detach().abs().max()), diff


def test_query_moved_to_the_model_device(small_model):
    """A CPU query to a model on another device (the meta device stands in for a GPU)."""
    x, model = small_model
    meta = copy.deepcopy(model).to("meta")
    q = meta._check(x[:4])
    assert q.device.type == "meta" and q.dtype == torch.float64
    h = meta(x[:4])
    assert h.device.type == "meta" and h.shape == (4, 5, 2)
    assert meta.features(x[:4]).device.type == "meta"


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a GPU")
def test_query_moved_to_the_gpu(small_model):
    x, model = small_model
    gpu = copy.deepcopy(model).to("cuda")
    h = gpu(x[:4])
    assert h.device.type == "cuda"
    torch.testing.assert_close(h.cpu(), model(x[:4]), atol=1e-12, rtol=0)


# -- float32 runs -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sphere_fits():
    ds = Sphere(10, seed=0)
    x = ds.sample(400, seed=1)
    cfg = LSMLConfig(n_centres=30, n_iter=20, n_restarts=2)
    return ds, {dt: fit_lsml(x, cfg, dtype=dt) for dt in (torch.float32, torch.float64)}


def test_float32_training_is_as_accurate(sphere_fits):
    """Trained in float32, the tangent spaces are as good as in float64 (within 1e-3 sin^2)."""
    ds, fits = sphere_fits
    q = ds.sample(300, seed=2)
    err = {}
    for dt, (model, rep) in fits.items():
        assert model.theta.dtype == dt and model.anchors.dtype == dt
        assert rep.train_error == rep.train_error and rep.heldout_error < 0.1, rep
        basis = model.tangent_basis(q).detach()
        assert basis.dtype == dt and bool(torch.isfinite(basis).all())
        err[dt] = float(principal_angle_sin2(basis.double(), ds.tangent_basis(q)).mean())
    assert err[torch.float64] < 0.01, err
    assert err[torch.float32] < err[torch.float64] + 1e-3, err


def test_float32_forward_matches_float64(sphere_fits):
    """The float64 model cast to float32 gives H to float32 accuracy at 500 points."""
    ds, fits = sphere_fits
    model = fits[torch.float64][0]
    m32 = copy.deepcopy(model).to(torch.float32)
    q = ds.sample(500, seed=3)
    h64, h32 = model(q).detach(), m32(q.float()).detach()
    diff = float((h32.double() - h64).abs().max() / h64.abs().max())
    assert diff < 1e-5, diff
    sin2 = principal_angle_sin2(m32.tangent_basis(q).double(), model.tangent_basis(q)).detach()
    assert float(sin2.max()) < 1e-5, float(sin2.max())  # sin^2 resolves ~ float32 eps


def test_sigma2_is_tens_in_neighbour_units(sphere_fits):
    """The width the docstring quotes: sigma^2 is tens of squared neighbour distances, not ~1."""
    _, fits = sphere_fits
    rep = fits[torch.float64][1]
    assert 5 < rep.sigma2 < 500, rep.sigma2
