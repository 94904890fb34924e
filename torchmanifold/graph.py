"""Neighbour graphs of training data: k-NN, temporal and cross-trajectory neighbours, as pairs."""

from __future__ import annotations

import torch


def knn_indices(x: torch.Tensor, k: int, chunk: int = 2048) -> torch.Tensor:
    """Indices of the k nearest other points of each point.

    Args:
        x: (N, D) points.
        k: neighbours per point, k < N.

    Returns:
        (N, k) long indices, nearest first, excluding the point itself.
    """
    out = []
    for i in range(0, len(x), chunk):
        d2 = torch.cdist(x[i : i + chunk], x).square()
        rows = torch.arange(i, min(i + chunk, len(x)))
        d2[rows - i, rows] = float("inf")
        out.append(d2.topk(k, dim=1, largest=False).indices)
    return torch.cat(out)


def nearest_neighbour_distances(x: torch.Tensor) -> torch.Tensor:
    """(N, D) -> (N,) distance of each point to its nearest other point."""
    idx = knn_indices(x, 1)[:, 0]
    return (x - x[idx]).norm(dim=1)


def neighbour_pairs(
    x: torch.Tensor, set_ids: torch.Tensor, k: int, cross: int, temporal: bool
) -> tuple[torch.Tensor, torch.Tensor]:
    """Unordered neighbour pairs (i < j) of the training graph.

    The graph is the symmetrised k-NN graph, plus, when ``temporal`` (trajectory input), each
    point's predecessor/successor on its own trajectory and its ``cross`` nearest points on each
    other trajectory. Without cross-trajectory pairs every difference vector points along the
    trajectories and the across column of H is unconstrained.

    Args:
        x: (N, D) normalised points.
        set_ids: (N,) trajectory index of each point (all zero for a point cloud).
        k: k-NN neighbours per point.
        cross: forced neighbours per point on each other trajectory.
        temporal: add temporal neighbours i, i+1 within a trajectory.

    Returns:
        pairs (P, 2) long with i < j, and is_cross (P,) bool (ends on different trajectories).
    """
    n = len(x)
    i_knn = knn_indices(x, k)  # (N, k)
    src = [torch.arange(n).repeat_interleave(k)]
    dst = [i_knn.reshape(-1)]
    if temporal:
        same = set_ids[1:] == set_ids[:-1]
        a = torch.arange(n - 1)[same]
        src.append(a)
        dst.append(a + 1)
    n_sets = int(set_ids.max()) + 1
    if cross > 0 and n_sets > 1:
        for s in range(n_sets):
            members = (set_ids == s).nonzero()[:, 0]
            for t in range(n_sets):
                if t == s:
                    continue
                tgt = (set_ids == t).nonzero()[:, 0]
                kk = min(cross, len(tgt))
                near = torch.cdist(x[members], x[tgt]).topk(kk, dim=1, largest=False).indices
                src.append(members.repeat_interleave(kk))
                dst.append(tgt[near.reshape(-1)])
    s, d = torch.cat(src), torch.cat(dst)
    lo, hi = torch.minimum(s, d), torch.maximum(s, d)
    keep = lo != hi
    pairs = torch.unique(torch.stack([lo[keep], hi[keep]], 1), dim=0)
    is_cross = set_ids[pairs[:, 0]] != set_ids[pairs[:, 1]]
    return pairs, is_cross


def adjacency(pairs: torch.Tensor, n: int) -> list[list[int]]:
    """Adjacency lists of an undirected graph given by (P, 2) pairs."""
    adj: list[list[int]] = [[] for _ in range(n)]
    for i, j in pairs.tolist():
        adj[i].append(j)
        adj[j].append(i)
    return adj
