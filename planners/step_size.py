"""The step size of both planners from the training data (seed section 5.3)."""

from __future__ import annotations

import torch

from torchmanifold import LSML, Snake, SnakeConfig, stack_data
from torchmanifold.graph import neighbour_pairs


def neighbour_step_size(
    model: LSML,
    data,
    n_neighbours: int | None = None,
    cross_neighbours: int | None = None,
    max_pairs: int = 2000,
    seed: int = 0,
    snake: SnakeConfig | None = None,
) -> float:
    """Mean geodesic distance between neighbouring training points.

    "Neighbouring" means the pairs of LSML's own training graph: the symmetrised
    ``n_neighbours``-nearest-neighbour graph plus, for trajectory input, each point's temporal
    successor and its ``cross_neighbours`` nearest points on every other trajectory. Geodesic
    distances are snake lengths on ``model``; at most ``max_pairs`` pairs, drawn with ``seed``,
    are measured.

    Args:
        model: the learned manifold.
        data: the training data, as given to :func:`torchmanifold.fit_lsml`.
        n_neighbours: k of the graph; ``None`` (the default) uses the graph the model was
            trained on (:attr:`torchmanifold.LSML.n_neighbours`).
        cross_neighbours: forced cross-trajectory neighbours; ``None`` uses the model's.
        max_pairs: at most this many pairs are measured.
        seed: seed of the choice of pairs.
        snake: settings of the snakes that measure the geodesics.

    Returns:
        dx [configuration units].
    """
    k = model.n_neighbours if n_neighbours is None else n_neighbours
    cross = model.cross_neighbours if cross_neighbours is None else cross_neighbours
    x, ids, temporal = stack_data(data, model.theta.dtype)
    pairs, _ = neighbour_pairs(x / model.neighbour_scale, ids, k, cross, temporal)
    if len(pairs) > max_pairs:
        pick = torch.randperm(len(pairs), generator=torch.Generator().manual_seed(seed))[:max_pairs]
        pairs = pairs[pick]
    lengths = Snake(model, snake).distance(x[pairs[:, 0]], x[pairs[:, 1]])
    return float(lengths.mean())
