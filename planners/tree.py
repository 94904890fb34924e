"""A tree of configurations: a vertex buffer, parents, paths to the root, a nearest index."""

from __future__ import annotations

import numpy as np

from .nearest import LinearIndex, NearestIndex
from .space import Nearest, Space


class Tree:
    """A tree of configurations rooted at one vertex, grown by appending children.

    Args:
        root: (D,) the root configuration (copied).
        toward_root: whether the robot moves toward the root along this tree's edges (a goal
            tree): then an edge is judged child -> parent, else parent -> child.
        index: the nearest-vertex index of the vertices (:meth:`Space.index`); None searches
            linearly with ``space``, or (without a space) cannot answer :meth:`nearest`.
        space: the space whose linear search serves as the index when ``index`` is None.
    """

    def __init__(
        self,
        root: np.ndarray,
        toward_root: bool = False,
        index: NearestIndex | None = None,
        space: Space | None = None,
    ) -> None:
        self._verts = np.empty((256, len(root)))
        self._verts[0] = root
        self.parents: list[int] = [-1]
        self.toward_root = toward_root
        if index is None and space is not None:
            index = LinearIndex(space)
        self.index = index

    def __len__(self) -> int:
        return len(self.parents)

    @property
    def vertices(self) -> np.ndarray:
        """(V, D) the vertices in insertion order (a view of the buffer: do not write)."""
        return self._verts[: len(self.parents)]

    def add(self, q: np.ndarray, parent: int) -> int:
        """Append q (D,) as a child of vertex ``parent``; returns its index."""
        n = len(self.parents)
        if n == len(self._verts):
            self._verts = np.concatenate([self._verts, np.empty_like(self._verts)])
        self._verts[n] = q
        self.parents.append(parent)
        return n

    def nearest(self, query: np.ndarray) -> Nearest:
        """The vertex nearest to ``query`` (D,) in the index's space."""
        return self.index.nearest(query, self._verts[: len(self.parents)])

    def path_to_root(self, i: int) -> list[int]:
        """Vertex indices from i to the root, both included."""
        out = [i]
        parents = self.parents
        while parents[out[-1]] >= 0:
            out.append(parents[out[-1]])
        return out
