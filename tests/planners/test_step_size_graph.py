"""The step size measures the graph the model was trained on, not a default one."""

import torch

from planners import neighbour_step_size
from torchmanifold import LSMLConfig, Snake, fit_lsml
from torchmanifold.graph import neighbour_pairs


def _mean_snake_length(model, x, ids, k, cross, temporal):
    pairs, _ = neighbour_pairs(x / model.neighbour_scale, ids, k, cross, temporal)
    return float(Snake(model).distance(x[pairs[:, 0]], x[pairs[:, 1]]).mean())


def test_step_size_uses_the_training_graph(sphere):
    """A model trained with n_neighbours=5: dx is measured on the k=5 graph (once k=8)."""
    x = sphere.sample(150, seed=4)
    model, _ = fit_lsml(x, LSMLConfig(n_centres=15, n_iter=5, n_restarts=1, n_neighbours=5))
    ids = torch.zeros(150, dtype=torch.long)
    dx = neighbour_step_size(model, x)
    assert dx == _mean_snake_length(model, x, ids, 5, 2, False)
    assert dx != _mean_snake_length(model, x, ids, 8, 2, False)
    assert neighbour_step_size(model, x, n_neighbours=8) == _mean_snake_length(
        model, x, ids, 8, 2, False
    )


def test_step_size_uses_the_training_cross_neighbours(sphere):
    """Trajectories trained with cross_neighbours=0: no forced cross pairs in the step size."""
    x = sphere.sample(90, seed=5)
    trajs = [x[:30], x[30:60], x[60:]]
    cfg = LSMLConfig(n_centres=10, n_iter=3, n_restarts=1, n_neighbours=4, cross_neighbours=0)
    model, _ = fit_lsml(trajs, cfg)
    ids = torch.arange(3).repeat_interleave(30)
    dx = neighbour_step_size(model, trajs)
    assert dx == _mean_snake_length(model, x, ids, 4, 0, True)
    assert dx != _mean_snake_length(model, x, ids, 8, 2, True)
