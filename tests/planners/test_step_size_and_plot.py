"""The step size from training neighbours, and the tree plot."""

import matplotlib
import torch

from planners import RRT, FreeEvaluator, RRTConfig, neighbour_step_size, plot_tree
from torchmanifold.graph import neighbour_pairs

matplotlib.use("Agg")


def test_step_size_is_mean_neighbour_geodesic(sphere, model):
    x = sphere.sample(600, seed=4)
    dx = neighbour_step_size(model, x)
    pairs, _ = neighbour_pairs(
        x / model.neighbour_scale, torch.zeros(600, dtype=torch.long), 8, 2, False
    )
    chord = (x[pairs[:, 0]] - x[pairs[:, 1]]).norm(dim=1).mean()
    truth = sphere.geodesic(x[pairs[:, 0]], x[pairs[:, 1]]).mean()
    assert float(chord) <= dx  # a geodesic is no shorter than its chord
    assert abs(dx - float(truth)) / float(truth) < 0.01


def test_step_size_is_seeded(sphere, model):
    x = sphere.sample(600, seed=4)
    assert neighbour_step_size(model, x, max_pairs=100, seed=1) == neighbour_step_size(
        model, x, max_pairs=100, seed=1
    )


def test_plot_tree_draws_tree_and_path(problem, tmp_path):
    import matplotlib.pyplot as plt

    res = RRT(problem, FreeEvaluator(), RRTConfig(step_size=0.3, max_iterations=50)).solve()
    ax = plot_tree(res, dims=(0, 1), goal=problem.goal, labels=("q0", "q1"), title="cRRT")
    assert len(ax.collections) >= 2 and len(ax.lines) >= 2
    ax.figure.savefig(tmp_path / "tree.png")
    assert (tmp_path / "tree.png").stat().st_size > 5000
    plt.close(ax.figure)
