"""The step size of both planners from the training data (seed section 5.3)."""

from __future__ import annotations

import torch

from torchmanifold import LSML, Snake, SnakeConfig, stack_data
from torchmanifold.graph import neighbour_pairs


def neighbour_step_size(
    model: LSML,
    data,
    n_neighbours: int = 8,
    cross_neighbours: int = 2,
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

    Returns:
        dx [configuration units].
    """
    x, ids, temporal = stack_data(data, model.theta.dtype)
    pairs, _ = neighbour_pairs(
        x / model.neighbour_scale, ids, n_neighbours, cross_neighbours, temporal
    )
    if len(pairs) > max_pairs:
        pick = torch.randperm(len(pairs), generator=torch.Generator().manual_seed(seed))[:max_pairs]
        pairs = pairs[pick]
    lengths = Snake(model, snake).distance(x[pairs[:, 0]], x[pairs[:, 1]])
    return float(lengths.mean())
