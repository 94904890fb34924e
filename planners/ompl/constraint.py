"""An analytic equality constraint F(q) = 0 on configurations, with its Jacobian and a Newton
projection (no OMPL import): what OMPL's ``ProjectedStateSpace`` plans on."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidConfigError, PlannerError


def numerical_jacobian(
    function: Callable[[np.ndarray], np.ndarray], q: np.ndarray, step: float = 1e-7
) -> np.ndarray:
    """The central-difference Jacobian of ``function`` at q.

    Args:
        function: F, (D,) -> (k,).
        q: (D,) the point [configuration units].
        step: the difference step [configuration units]; the error is O(step^2) for smooth F
            plus rounding of order eps * |F| / step.

    Returns:
        (k, D) dF/dq.
    """
    q = np.asarray(q, dtype=np.float64)
    cols = []
    for i in range(len(q)):
        e = np.zeros_like(q)
        e[i] = step
        cols.append((np.asarray(function(q + e)) - np.asarray(function(q - e))) / (2 * step))
    return np.stack(cols, axis=1)


@dataclass(frozen=True)
class AnalyticConstraint:
    """The task constraint F(q) = 0 with F: (D,) -> (k,), a (D - k)-dimensional manifold.

    Attributes:
        function: F, a (D,) configuration [configuration units] -> (k,) residuals in the
            constraint's own units (for the arm: metres and radians), zero on the manifold.
        dim: D, the configuration dimension.
        codim: k, the number of residuals (the manifold's co-dimension), 1 <= k < D.
        jacobian: (D,) -> (k, D) dF/dq; None uses :func:`numerical_jacobian` (2D evaluations
            of F per Jacobian: slower, and only as accurate as its difference step).
        tolerance: a configuration satisfies the constraint where ||F(q)||_2 <= tolerance;
            projections iterate until then [F's units].
        max_iterations: Newton iterations of one projection.
        name: what the constraint is, for messages.
    """

    function: Callable[[np.ndarray], np.ndarray]
    dim: int
    codim: int
    jacobian: Callable[[np.ndarray], np.ndarray] | None = None
    tolerance: float = 1e-6
    max_iterations: int = 50
    name: str = "constraint"

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise InvalidConfigError(f"function must be callable; got {type(self.function)}")
        if self.jacobian is not None and not callable(self.jacobian):
            raise InvalidConfigError(f"jacobian must be callable or None; got {self.jacobian!r}")
        for name, v, lo in (("dim", self.dim, 2), ("codim", self.codim, 1)):
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise InvalidConfigError(f"{name} must be an integer >= {lo}; got {v!r}")
        if self.codim >= self.dim:
            raise InvalidConfigError(f"codim must be < dim={self.dim}; got {self.codim}")
        t = self.tolerance
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not (
            math.isfinite(t) and t > 0
        ):
            raise InvalidConfigError(f"tolerance must be a finite number > 0; got {t!r}")
        m = self.max_iterations
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise InvalidConfigError(f"max_iterations must be an integer >= 1; got {m!r}")

    def residual(self, q: np.ndarray) -> np.ndarray:
        """(k,) F(q) for a (D,) configuration.

        Raises:
            PlannerError: F returned another shape.
        """
        f = np.asarray(self.function(np.array(q, dtype=np.float64)), dtype=np.float64)
        if f.shape != (self.codim,):
            raise PlannerError(f"{self.name}: F must return shape ({self.codim},); got {f.shape}")
        return f

    def jacobian_at(self, q: np.ndarray) -> np.ndarray:
        """(k, D) dF/dq at a (D,) configuration.

        Raises:
            PlannerError: the Jacobian has another shape.
        """
        q = np.array(q, dtype=np.float64)
        j = numerical_jacobian(self.residual, q) if self.jacobian is None else self.jacobian(q)
        j = np.asarray(j, dtype=np.float64)
        if j.shape != (self.codim, self.dim):
            raise PlannerError(
                f"{self.name}: the Jacobian must have shape ({self.codim}, {self.dim}); "
                f"got {j.shape}"
            )
        return j

    def violation(self, q: np.ndarray) -> float:
        """||F(q)||_2 of a (D,) configuration [F's units]."""
        return float(np.linalg.norm(self.residual(q)))

    def project(self, q: np.ndarray) -> tuple[np.ndarray, bool]:
        """Newton's method with the Jacobian's pseudo-inverse (least-norm steps), as OMPL's
        ``Constraint::project``: the (D,) projection of q and whether ||F|| reached the
        tolerance within ``max_iterations``."""
        x = np.array(q, dtype=np.float64)
        for _ in range(self.max_iterations):
            f = self.residual(x)
            if not np.isfinite(f).all():
                return x, False
            if float(np.linalg.norm(f)) <= self.tolerance:
                return x, True
            step = np.linalg.lstsq(self.jacobian_at(x), f, rcond=None)[0]
            x = x - step
        return x, float(np.linalg.norm(self.residual(x))) <= self.tolerance
