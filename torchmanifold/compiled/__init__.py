"""Compiled single-query mirror of Projection, Snake.nearest and walk (Numba, CPU float64).

mRRT asks one question at a time (project one sample, find the nearest of the tree's vertices,
step along one snake); on batches of 1-16 points the torch path spends its time dispatching
small operations. :class:`CompiledManifold` answers the same questions with per-point compiled
loops that do the arithmetic of :mod:`torchmanifold.kernels` in the same order, in strict
IEEE float64 (no fastmath), so its answers equal the torch path's to rounding. The tests hold
recorded planning queries to the same vertex, and to points within 1e-9 wherever the torch path
itself is determined that well, which is all but the rare queries whose chord projections
amplify rounding (there the reference moves more under a one-ulp change of the query). The torch
path stays the reference and serves batches and GPUs.

Numba is optional: without it :meth:`CompiledManifold.available` is False and construction
raises :class:`~torchmanifold.TorchManifoldError`. Compiled code is cached on disk
(``cache=True``) so only the first process compiles (about 10 s here; then about half a second to
load). The cache lives where Numba puts it: ``$NUMBA_CACHE_DIR`` when that is set (set it for
read-only installs, CI caches or containers), else ``__pycache__`` next to this package, else
Numba's user-wide cache directory when the package directory is not writable.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import torch

from ..config import ProjectionConfig, SnakeConfig
from ..exceptions import InvalidArgumentError, TorchManifoldError
from ..lsml import LSML

__all__ = ["CompiledManifold"]


class CompiledManifold:
    """Single-query mirror of Projection, Snake and walk for a CPU float64 LSML.

    The model's arrays are copied at construction: a model trained or moved afterwards needs a
    new object. Construction also compiles the kernels (or loads them from the disk cache), so
    the first object in a process takes about 10 s cold here and 0.5 s warm; later ones are
    immediate.

    Args:
        model: a float64 LSML on the CPU.
        projection: settings of :class:`~torchmanifold.Projection` (random samples and snake
            chords); default ``ProjectionConfig()``.
        snake: settings of :class:`~torchmanifold.Snake`, ``n_candidates`` included; default
            ``SnakeConfig()``.
        inline_exp: how the kernels take exp: True inline (``_exp.exp`` in the form that
            equals the C library's exp here, bit for bit, and faster), False by calling the C
            library, None (default) inline where ``_exp.matching_form()`` finds a form, else
            the C library. The answers are the same either way.

    Attributes:
        inline_exp: whether the kernels take exp inline.

    Raises:
        TorchManifoldError: numba is not importable, or ``inline_exp=True`` where the inline
            exp does not match the C library's here.
        InvalidArgumentError: the model is not float64 or not on the CPU.
    """

    def __init__(
        self,
        model: LSML,
        projection: ProjectionConfig | None = None,
        snake: SnakeConfig | None = None,
        inline_exp: bool | None = None,
    ) -> None:
        if not self.available():
            raise TorchManifoldError(
                "CompiledManifold needs numba, which is not importable; install numba "
                "(pip install numba) or use the torch path (Projection, Snake, walk)"
            )
        if model.theta.dtype != torch.float64 or model.theta.device.type != "cpu":
            raise InvalidArgumentError(
                "CompiledManifold needs a float64 model on the CPU; got "
                f"{model.theta.dtype} on {model.theta.device} (use model.double().cpu())"
            )
        from . import _exp, _numba

        self._nb = _numba
        form = _exp.LIBM if inline_exp is False else _exp.matching_form()
        if inline_exp and form == _exp.LIBM:
            raise TorchManifoldError(
                "inline_exp=True, but neither form of the inline exp equals the C library's "
                "exp here (another libc?); pass inline_exp=None or False"
            )
        self.inline_exp = form != _exp.LIBM
        self.model = model
        self.projection_config = projection or ProjectionConfig()
        self.snake_config = snake or SnakeConfig()
        pc, sc = self.projection_config, self.snake_config
        with torch.no_grad():
            dim, d, f = model.theta.shape
            w = model.scale * model.theta.reshape(dim * d, f)  # as LSML._tangents computes it
            c = model.centres
            arr = [w.T, c.T, c.square().sum(1), model.offset, model.anchors]
            w, c, csq, offset, anchors = (np.ascontiguousarray(t.numpy()) for t in arr)
            s = torch.linspace(0, 1, sc.n_points, dtype=torch.float64)  # Snake's chord fractions
        block = _numba.ROW_BLOCK  # zero columns: H(x)'s sum vectorises without a remainder
        w = np.concatenate([w, np.zeros((len(w), -w.shape[1] % block))], axis=1)
        ns = model.neighbour_scale
        self._dim = dim
        self._model = (
            w,
            c,
            csq,
            offset,
            float(model.scale),
            float(model.sigma2),
            int(model.constant_feature),
            d,
            dim * float(torch.finfo(torch.float64).eps),  # orthonormalize's rank tolerance
            form,
        )
        self._anchors = anchors
        self._anchor_cols = np.ascontiguousarray(anchors.T)  # (D, M): the kernels scan columns
        self._s = np.ascontiguousarray(s.numpy())
        self._pcfg = np.array(
            [pc.step_size, pc.max_step * ns, pc.tol * ns, pc.rtol, pc.max_iter], dtype=np.float64
        )
        self._scfg = np.array(
            [sc.step_size, sc.max_step * ns, sc.rtol, sc.n_iter], dtype=np.float64
        )
        self._compile()

    def _compile(self) -> None:
        """Compile every kernel now, or load it from the disk cache: one query of each kind on
        the model's own anchors, with the argument types of real queries. The first real query,
        and a planner's timed solve, then pays nothing for the JIT (about 10 s cold here)."""
        a = self._anchors
        self.project(a[0])
        self.snake(a[0], a[min(1, len(a) - 1)])
        _, _, path = self.nearest(a[0], a[: min(2, len(a))])
        self.walk(path, 1.0)

    @staticmethod
    def available() -> bool:
        """Whether numba is importable (the compiled path can be built)."""
        return importlib.util.find_spec("numba") is not None

    def _point(self, name: str, x) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=np.float64)
        if x.shape != (self._dim,):
            raise InvalidArgumentError(f"{name} must have shape ({self._dim},); got {x.shape}")
        return x

    def _rows(self, name: str, x) -> np.ndarray:
        x = np.ascontiguousarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self._dim or len(x) == 0:
            raise InvalidArgumentError(
                f"{name} must have shape (M, {self._dim}) with M >= 1; got {x.shape}"
            )
        return x

    def project(self, x: np.ndarray) -> tuple[np.ndarray, bool, int]:
        """Project one point, as ``Projection(model, projection)(x[None])``.

        Args:
            x: (D,) point [original units].

        Returns:
            point (D,), converged (tangential residual under tolerance), iterations used.
        """
        x = self._point("x", x)
        start = self._anchors[self._nb.nearest_column(x, self._anchor_cols)]
        p, ok, it = self._nb.project(x, start, *self._model, self._pcfg)
        return p, bool(ok), int(it)

    def snake(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
        """Relaxed snake, as ``Snake(model, snake, projection)(a[None], b[None])``.

        Args:
            a: (D,) start point (on the manifold).
            b: (D,) end point (on the manifold).

        Returns:
            path (T, D) from a to b, its length (the geodesic distance) [original units].
        """
        a, b = self._point("a", a), self._point("b", b)
        path, length, _ = self._nb.snake(
            a, b, self._s, self._anchors, self._anchor_cols, *self._model, self._pcfg, self._scfg
        )
        return path, float(length)

    def nearest(self, query: np.ndarray, nodes: np.ndarray) -> tuple[int, float, np.ndarray]:
        """Geodesically nearest node, as ``Snake(...).nearest(query[None], nodes)``: the
        ``n_candidates`` chord-nearest nodes, pruned by the chord bound of the first snake.

        Args:
            query: (D,) point.
            nodes: (M, D) candidate nodes.

        Returns:
            index of the chosen node, its geodesic length, and the winning path (T, D) from
            the node to the query.
        """
        q, nodes = self._point("query", query), self._rows("nodes", nodes)
        i, length, path, _ = self._nb.nearest(
            q,
            nodes,
            self.snake_config.n_candidates,
            self._s,
            self._anchors,
            self._anchor_cols,
            *self._model,
            self._pcfg,
            self._scfg,
        )
        return int(i), float(length), path

    def walk(self, path: np.ndarray, dx: float) -> np.ndarray:
        """Point at arc length dx along a path, as ``walk(path[None], dx).points[0]``.

        Args:
            path: (T, D) polyline, T >= 1 (a one-point path gives its point).
            dx: arc length [original units], > 0.

        Returns:
            (D,) the point; the path's end where the path is shorter than dx.
        """
        if not dx > 0:
            raise InvalidArgumentError(f"dx must be > 0; got {dx!r}")
        return self._nb.walk(self._rows("path", path), float(dx))
