"""Plots of a planner's tree and path, in two chosen coordinates or any 2-D map of them."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch

from .goals import Goal
from .result import PlanResult


def plot_tree(
    result: PlanResult,
    ax=None,
    dims: tuple[int, int] = (0, 1),
    coords: Callable[[torch.Tensor], torch.Tensor] | None = None,
    goal: torch.Tensor | Goal | None = None,
    labels: Sequence[str] | None = None,
    color: str = "tab:blue",
    title: str | None = None,
):
    """Draw the tree's edges, the path, the start and (optionally) the goal.

    Args:
        result: a planning result.
        ax: matplotlib axes (a new figure if None).
        dims: the two coordinates shown when ``coords`` is None.
        coords: maps (N, D) configurations to (N, 2) plot coordinates, e.g. the manifold's own
            coordinates; overrides ``dims``.
        goal: (D,) goal to mark, or a :class:`Goal` (its configuration, where it has one).
        labels: axis labels.
        color: colour of the tree.
        title: axes title.

    Returns:
        The axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    to2 = coords if coords is not None else (lambda x: x[:, list(dims)])
    v = to2(result.vertices).detach().cpu().numpy()
    par = result.parents.numpy()
    segs = [(v[par[i]], v[i]) for i in range(1, len(v))]
    ax.add_collection(LineCollection(segs, colors=color, linewidths=0.6, alpha=0.5))
    ax.scatter(
        v[:, 0], v[:, 1], s=3, color=color, alpha=0.6, label=f"{result.planner} tree ({len(v)})"
    )
    p = to2(result.path).detach().cpu().numpy()
    ax.plot(p[:, 0], p[:, 1], "-", color="tab:red", lw=2, label=f"path ({len(p)})")
    ax.plot(*p[0], "o", color="tab:green", ms=8, label="start")
    if isinstance(goal, Goal):  # a goal region without one configuration is not marked
        gq = goal.configuration()
        goal = None if gq is None else torch.from_numpy(gq)
    if goal is not None:
        g = to2(goal[None]).detach().cpu().numpy()[0]
        ax.plot(*g, "*", color="gold", mec="k", ms=14, label="goal")
    ax.autoscale()
    if labels:
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
    if title:
        ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    return ax
