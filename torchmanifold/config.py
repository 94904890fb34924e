"""Frozen, validated configurations of LSML training, projection and snakes."""

from __future__ import annotations

from dataclasses import dataclass

from ._validation import choice, fraction, non_negative, positive, positive_int
from .exceptions import InvalidArgumentError


@dataclass(frozen=True)
class LSMLConfig:
    """How an LSML warping field is parametrised and trained.

    Attributes:
        manifold_dim: intrinsic dimension d (d < D is checked against the data).
        n_centres: number K of Gaussian RBF centres, chosen by k-means (capped at N).
        width_scale: sigma^2 = width_scale * mean over centres of the squared distance to the
            nearest other centre (Dollar's ``rbfscale``; 2 is his default).
        constant_feature: append a constant feature, so far from the data H tends to a global
            average tangent space instead of 0.
        n_neighbours: k of the symmetrised k-nearest-neighbour graph.
        cross_neighbours: for trajectory input, neighbours forced on each *other* trajectory per
            point, so that the across-trajectory column of H is constrained.
        lam_eps: weight of sum ||eps_ij||^2 (fixes the scale of H together with lam_theta).
        lam_theta: weight of ||Theta||_F^2 (weight decay; couples distant regions).
        n_iter: alternations of the eps-step and the theta-step.
        n_restarts: R restarts run batched; the one with the lowest regularised error is kept.
        theta_solver: "adam" (Adam steps with eps fixed) or "ridge" (exact closed-form solve).
        adam_steps: Adam steps per alternation.
        adam_lr: Adam learning rate of the whitened parameters (theta times the Cholesky
            factor of the feature Gram matrix), where the objective is well conditioned.
        init: "pca" (Theta fitted to sign-aligned local-PCA frames; restarts add noise) or
            "random" (Dollar's random init).
        init_noise: relative noise added to the PCA init of restarts after the first.
        holdout: fraction of neighbour pairs held out to report a test error.
        kmeans_iter: Lloyd iterations of the k-means that places the centres.
        seed: seed of every random choice in training, 0 <= seed < 2**63.
    """

    manifold_dim: int = 2
    n_centres: int = 50
    width_scale: float = 2.0
    constant_feature: bool = False
    n_neighbours: int = 8
    cross_neighbours: int = 2
    lam_eps: float = 1e-3
    lam_theta: float = 1e-3
    n_iter: int = 50
    n_restarts: int = 4
    theta_solver: str = "adam"
    adam_steps: int = 5
    adam_lr: float = 1e-3
    init: str = "pca"
    init_noise: float = 0.1
    holdout: float = 0.1
    kmeans_iter: int = 30
    seed: int = 0

    def __post_init__(self) -> None:
        positive_int("manifold_dim", self.manifold_dim)
        positive_int("n_centres", self.n_centres)
        positive("width_scale", self.width_scale)
        positive_int("n_neighbours", self.n_neighbours)
        positive_int("cross_neighbours", self.cross_neighbours, minimum=0)
        positive("lam_eps", self.lam_eps)
        positive("lam_theta", self.lam_theta)
        positive_int("n_iter", self.n_iter, minimum=0)
        positive_int("n_restarts", self.n_restarts)
        choice("theta_solver", self.theta_solver, ("adam", "ridge"))
        positive_int("adam_steps", self.adam_steps)
        positive("adam_lr", self.adam_lr)
        choice("init", self.init, ("pca", "random"))
        non_negative("init_noise", self.init_noise)
        fraction("holdout", self.holdout, open_right=True)
        positive_int("kmeans_iter", self.kmeans_iter)
        positive_int("seed", self.seed, minimum=0, below=2**63)


@dataclass(frozen=True)
class ProjectionConfig:
    """Gradient projection x' <- x' + alpha Q Q^T (x - x'), Q = orth(H(x')).

    Attributes:
        step_size: alpha in (0, 1]; 1 is a Gauss-Newton step.
        max_step: cap of each update's length, in units of the model's neighbour scale
            (median nearest-neighbour distance of the training data). Small steps keep tangent
            moves from drifting off a curved manifold.
        tol: absolute part of the stopping test, in neighbour-scale units.
        rtol: relative part: converged when the tangential residual ||Q^T (x - x')|| is at
            most tol * scale + rtol * ||x - x'||, i.e. x - x' is normal to the manifold to within
            an angle of about rtol for points far off it.
        max_iter: iteration cap.

    Far from a curved manifold the Gauss-Newton step overshoots (on a sphere of radius R, a
    point at distance rho needs alpha < 2 / (1 + rho / R)), so each point's alpha is halved
    whenever its residual grows, and grows back by 1.5x (up to step_size) when it falls.
    """

    step_size: float = 1.0
    max_step: float = 0.1
    tol: float = 1e-6
    rtol: float = 1e-4
    max_iter: int = 100

    def __post_init__(self) -> None:
        positive("step_size", self.step_size)
        if self.step_size > 1:
            fraction("step_size", self.step_size)
        positive("max_step", self.max_step)
        positive("tol", self.tol)
        non_negative("rtol", self.rtol)
        positive_int("max_iter", self.max_iter)


@dataclass(frozen=True)
class SnakeConfig:
    """Active-contour geodesics: T points relaxed by the tangent-projected length gradient.

    Attributes:
        n_points: T, points of a snake including both fixed end points.
        n_iter: relaxation iterations cap.
        step_size: alpha of x_k <- x_k - alpha Q Q^T (2 x_k - x_{k-1} - x_{k+1}); < 0.5 keeps the
            discrete Laplacian step stable.
        max_step: cap of each point's move per iteration, in neighbour-scale units.
        rtol: a snake stops when the relative change of its length is below rtol.
        n_candidates: geodesic nearest-neighbour queries relax snakes only to this many
            Euclidean-nearest candidates (0 means all nodes: exhaustive).
    """

    n_points: int = 16
    n_iter: int = 100
    step_size: float = 0.45
    max_step: float = 0.1
    rtol: float = 1e-6
    n_candidates: int = 8

    def __post_init__(self) -> None:
        positive_int("n_points", self.n_points, minimum=2)
        positive_int("n_iter", self.n_iter, minimum=0)
        if not isinstance(self.step_size, (int, float)) or not 0 < self.step_size < 0.5:
            raise InvalidArgumentError(
                f"step_size must be in (0, 0.5) for a stable snake; got {self.step_size!r}"
            )
        positive("max_step", self.max_step)
        positive("rtol", self.rtol)
        positive_int("n_candidates", self.n_candidates, minimum=0)
