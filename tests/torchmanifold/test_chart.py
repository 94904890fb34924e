"""Chart coordinates unroll a learned swiss roll: distances follow the true geodesics."""

import pytest
import torch

from torchmanifold import Chart, InsufficientDataError, LSMLConfig, fit_lsml
from torchmanifold.datasets import SwissRoll


@pytest.fixture(scope="module")
def roll():
    ds = SwissRoll(10, seed=0)
    x = ds.sample(500, seed=1)
    model, _ = fit_lsml(x, LSMLConfig(n_centres=40))
    return ds, x, model, Chart(model, x)


def test_chart_distances_follow_geodesics(roll):
    ds, _, _, chart = roll
    a, b = ds.sample(200, seed=3), ds.sample(200, seed=4)
    dc, dg = (chart(a) - chart(b)).norm(dim=1), ds.geodesic(a, b)
    assert torch.corrcoef(torch.stack([dc, dg]))[0, 1] > 0.99
    assert float(((dc - dg).abs() / dg).median()) < 0.1


def test_chart_of_training_points_is_their_mds_coordinates(roll):
    _, x, _, chart = roll
    torch.testing.assert_close(chart(x[:20]), chart.coords[:20])


def test_chart_shape(roll):
    ds, _, model, chart = roll
    assert chart(ds.sample(7, seed=9)).shape == (7, model.manifold_dim)


def test_disconnected_graph_is_rejected():
    a = SwissRoll(10, seed=0).sample(60, seed=1)
    x = torch.cat([a, a + 100.0])  # two far-apart copies
    model, _ = fit_lsml(x, LSMLConfig(n_centres=10, n_iter=2, n_restarts=1, n_neighbours=4))
    with pytest.raises(InsufficientDataError, match="disconnected"):
        Chart(model, x, n_neighbours=4)
