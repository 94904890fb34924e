"""Training of LSML by alternation: closed-form eps, Adam (or ridge) theta, batched restarts."""

from __future__ import annotations

import functools
import hashlib
import json
import time
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from tqdm.auto import tqdm

from ._validation import as_points, float_dtype
from .config import LSMLConfig
from .exceptions import DimensionError, InsufficientDataError, InvalidArgumentError
from .graph import adjacency, nearest_neighbour_distances, neighbour_pairs
from .lsml import LSML


@dataclass
class TrainingReport:
    """What training did and how well it fits.

    Attributes:
        loss_history: regularised objective after each alternation, one list per restart.
        best_restart: index of the restart kept.
        train_error: sum_P min_eps ||H eps - Delta||^2 / sum_P ||Delta||^2 on training pairs.
        heldout_error: the same on held-out pairs (nan if none held out).
        n_pairs: training pairs used.
        n_cross_pairs: of those, pairs joining two different trajectories.
        n_heldout: held-out pairs.
        sigma2: RBF width sigma^2 in normalised units.
        neighbour_scale: median nearest-neighbour distance [original units].
        time_s: wall time of training [s].
        config: the configuration trained with.
    """

    loss_history: list[list[float]]
    best_restart: int
    train_error: float
    heldout_error: float
    n_pairs: int
    n_cross_pairs: int
    n_heldout: int
    sigma2: float
    neighbour_scale: float
    time_s: float
    config: LSMLConfig = field(repr=False)


#: Torch intra-op threads that training runs with. Parallel reductions and BLAS calls sum in an
#: order that depends on the thread count, so training pins it (and restores the caller's count
#: afterwards) to give bit-identical models whatever ``torch.set_num_threads`` says.
TRAINING_THREADS = 1

MAX_TRAINING_POINTS = 20_000
"""The most points :func:`fit_lsml` trains on. Training memory grows with the neighbour pairs
(about 11 per point) times the features and restarts: 1.3 GB peak at this size (measured on a
10-D sphere with the default config), where 10^6 points would need tens of GB. Subsample
denser data (every k-th sample of each trajectory)."""


@contextmanager
def pinned_threads(n: int = TRAINING_THREADS) -> Iterator[None]:
    """Run the body with ``torch.set_num_threads(n)``; restore the previous count on exit.

    The count is process-wide while the body runs (torch has no per-call setting), so torch work
    in other Python threads of the process runs with ``n`` threads meanwhile; nothing outlives
    the call, also when the body raises.
    """
    before = torch.get_num_threads()
    if before != n:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if torch.get_num_threads() != before:
            torch.set_num_threads(before)


def stack_data(data, dtype=torch.float64) -> tuple[torch.Tensor, torch.Tensor, bool]:
    """Validate training data and stack it.

    Args:
        data: (N, D) point cloud or a list of (N_i, D) trajectories (real values; tensors that
            require grad are detached, and all are moved to the CPU, where training runs).
        dtype: dtype of the result, torch.float32 or torch.float64.

    Returns:
        points (N, D), trajectory id of each point (N,) long, and whether the input was
        trajectories (temporal neighbours apply).

    Raises:
        InvalidArgumentError: another dtype, complex or non-finite data.
        DimensionError: bad shapes.
        InsufficientDataError: an empty list of trajectories.
    """
    float_dtype("dtype", dtype)
    if isinstance(data, torch.Tensor) or not isinstance(data, Sequence):
        x = as_points("data", data, dtype=dtype, device="cpu").detach()
        return x, torch.zeros(len(x), dtype=torch.long), False
    if len(data) == 0:
        raise InsufficientDataError("data is an empty list of trajectories")
    trajs = [
        as_points(f"data[{i}]", t, dtype=dtype, device="cpu").detach() for i, t in enumerate(data)
    ]
    dims = {t.shape[1] for t in trajs}
    if len(dims) != 1:
        raise DimensionError(f"all trajectories must have the same D; got D values {sorted(dims)}")
    ids = torch.cat([torch.full((len(t),), i, dtype=torch.long) for i, t in enumerate(trajs)])
    return torch.cat(trajs), ids, True


def kmeans(x: torch.Tensor, k: int, n_iter: int, gen: torch.Generator) -> torch.Tensor:
    """k-means++ seeding and Lloyd iterations: (N, D) -> (k, D) distinct centres."""
    n = len(x)
    first = torch.randint(n, (1,), generator=gen)
    c = [x[first[0]]]
    d2 = (x - c[0]).square().sum(1)
    for _ in range(1, k):
        if float(d2.sum()) <= 0:
            break
        nxt = torch.multinomial(d2 / d2.sum(), 1, generator=gen)[0]
        c.append(x[nxt])
        d2 = torch.minimum(d2, (x - x[nxt]).square().sum(1))
    cen = torch.stack(c)
    for _ in range(n_iter):
        lab = torch.cdist(x, cen).argmin(1)
        sums = torch.zeros_like(cen).index_add_(0, lab, x)
        cnt = torch.bincount(lab, minlength=len(cen)).to(x.dtype)
        new = torch.where(cnt[:, None] > 0, sums / cnt.clamp_min(1)[:, None], cen)
        if torch.equal(new, cen):
            break
        cen = new
    return torch.unique(cen, dim=0)


def rbf_width(centres: torch.Tensor, width_scale: float) -> torch.Tensor:
    """sigma^2 = width_scale * mean_k min_{l != k} ||mu_k - mu_l||^2 (squared distances)."""
    if len(centres) < 2:
        raise InsufficientDataError(f"need at least 2 distinct RBF centres; got {len(centres)}")
    d2 = torch.cdist(centres, centres).square()
    d2.fill_diagonal_(float("inf"))
    return width_scale * d2.min(1).values.mean()


def local_pca_frames(x: torch.Tensor, adj: list[list[int]], d: int) -> torch.Tensor:
    """Local-PCA tangent frames at each point, aligned along a BFS tree of the graph.

    Each frame is the top-d principal directions of the point and its graph neighbours; a
    child's frame is rotated onto its parent's by orthogonal Procrustes, so that neighbouring
    frames agree and Theta can be fitted to them smoothly.

    Args:
        x: (N, D) points.
        adj: adjacency lists of the neighbour graph.
        d: frame dimension.

    Returns:
        (N, D, d) orthonormal frames.
    """
    n, dim = x.shape
    frames = torch.empty(n, dim, d, dtype=x.dtype)
    for i in range(n):
        nb = x[[i, *adj[i]]]
        c = nb - nb.mean(0)
        _, vecs = torch.linalg.eigh(c.T @ c)
        frames[i] = vecs[:, -d:].flip(-1)
    seen = torch.zeros(n, dtype=torch.bool)
    for root in range(n):
        if seen[root]:
            continue
        seen[root] = True
        queue = deque([root])
        while queue:
            p = queue.popleft()
            for ch in adj[p]:
                if seen[ch]:
                    continue
                u, _, vt = torch.linalg.svd(frames[ch].T @ frames[p])
                frames[ch] = frames[ch] @ (u @ vt)
                seen[ch] = True
                queue.append(ch)
    return frames


def _cholesky_solve(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    # Cholesky, not linalg.solve: batched solve hangs in this torch build's MKL at ~180 unknowns.
    return torch.cholesky_solve(b, torch.linalg.cholesky(a))


def _eps_step(hbar: torch.Tensor, delta: torch.Tensor, lam: float) -> torch.Tensor:
    """eps = (H^T H + lam I)^-1 H^T Delta for (R, P, D, d) H and (P, D) Delta -> (R, P, d)."""
    d = hbar.shape[-1]
    hth = hbar.transpose(-1, -2) @ hbar + lam * torch.eye(d, dtype=hbar.dtype)
    htd = hbar.transpose(-1, -2) @ delta[None, :, :, None]  # (R, P, d, 1)
    return _cholesky_solve(hth, htd)[..., 0]


def _objective(theta, phi, delta, eps, cfg: LSMLConfig) -> torch.Tensor:
    """Regularised error per restart: (R,) = data + lam_eps ||eps||^2 + lam_theta ||Theta||^2."""
    hbar = torch.einsum("Rrck,pk->Rprc", theta, phi)
    res = (hbar @ eps[..., None])[..., 0] - delta
    return (
        res.square().sum((1, 2))
        + cfg.lam_eps * eps.square().sum((1, 2))
        + cfg.lam_theta * theta.square().sum((1, 2, 3))
    )


def _ridge_theta(phi, delta, eps, lam: float) -> torch.Tensor:
    """Exact theta minimiser for fixed eps: (R, dF, dF) systems, D right-hand sides."""
    r, p, d = eps.shape
    f = phi.shape[1]
    z = (eps[..., :, None] * phi[None, :, None, :]).reshape(r, p, d * f)  # (R, P, dF)
    a = z.transpose(1, 2) @ z + lam * torch.eye(d * f, dtype=phi.dtype)
    w = _cholesky_solve(a, z.transpose(1, 2) @ delta)  # (R, dF, D)
    return w.reshape(r, d, f, -1).permute(0, 3, 1, 2).contiguous()


def _balance(theta, eps, cfg: LSMLConfig) -> torch.Tensor:
    """Exact rescaling (c Theta, eps / c) that minimises the two homogeneous penalties."""
    a = cfg.lam_theta * theta.square().sum((1, 2, 3))
    b = cfg.lam_eps * eps.square().sum((1, 2))
    tiny = torch.finfo(theta.dtype).tiny  # 1e-300 would be 0 in float32
    c = (b / a.clamp_min(tiny)).clamp_min(tiny) ** 0.25
    return theta * c[:, None, None, None]


def pair_error(model: LSML, x: torch.Tensor, pairs: torch.Tensor) -> float:
    """sum min_eps ||H(xbar) eps - Delta||^2 / sum ||Delta||^2 over pairs (original units)."""
    if len(pairs) == 0:
        return float("nan")
    a, b = x[pairs[:, 0]], x[pairs[:, 1]]
    delta = b - a
    h = model._tangents((a + b) / 2)
    eps = torch.linalg.lstsq(h, delta[..., None]).solution
    res = (h @ eps)[..., 0] - delta
    return float(res.square().sum() / delta.square().sum())


def fit_lsml(
    data, config: LSMLConfig | None = None, *, progress: bool = False, dtype=torch.float64
) -> tuple[LSML, TrainingReport]:
    """Learn an LSML warping field from a point cloud or a list of trajectories.

    Args:
        data: (N, D) points, or a list of (N_i, D) trajectories (temporal and
            cross-trajectory neighbours are then added to the k-NN graph).
        config: training settings; defaults to ``LSMLConfig()``.
        progress: show a tqdm bar over alternations.
        dtype: dtype of the model and the computation (float64 by default).

    Returns:
        The trained model (best restart) and a :class:`TrainingReport`.

    Training is bit-reproducible: the same data, config and dtype give the same model in any
    process and under any ``torch.set_num_threads`` (it runs with :data:`TRAINING_THREADS`
    threads and restores the caller's count); :func:`training_key` names that model.

    Raises:
        InvalidArgumentError: NaN, inf or complex values in the data, or a dtype other than
            float32 and float64.
        DimensionError: bad shapes, or d >= D.
        InvalidArgumentError: also more than :data:`MAX_TRAINING_POINTS` points.
        InsufficientDataError: fewer points than neighbours + 1, fewer than d + 2 distinct
            points, fewer than 2 centres, or only coincident points as neighbours.
    """
    cfg = config or LSMLConfig()
    float_dtype("dtype", dtype)
    with pinned_threads(TRAINING_THREADS):
        return _fit(data, cfg, progress, dtype)


def _fit(data, cfg: LSMLConfig, progress: bool, dtype: torch.dtype) -> tuple[LSML, TrainingReport]:
    t0 = time.perf_counter()
    x, set_ids, temporal = stack_data(data, dtype)
    n, dim = x.shape
    if n > MAX_TRAINING_POINTS:
        raise InvalidArgumentError(
            f"data has N={n:,} points; training takes at most {MAX_TRAINING_POINTS:,} "
            "(subsample it, e.g. every k-th sample of each trajectory)"
        )
    d = cfg.manifold_dim
    if d >= dim:
        raise DimensionError(f"manifold_dim d={d} must be < D={dim}")
    if n <= cfg.n_neighbours:
        raise InsufficientDataError(
            f"need more points than n_neighbours={cfg.n_neighbours}; got N={n}"
        )
    gen = torch.Generator().manual_seed(cfg.seed)

    distinct = torch.unique(x, dim=0)
    if len(distinct) < d + 2:
        raise InsufficientDataError(
            f"data has {len(distinct)} distinct point(s); need at least manifold_dim + 2 = {d + 2}"
        )
    scale = nearest_neighbour_distances(distinct).median()  # duplicates would make it 0
    offset = x.mean(0)
    xn = (x - offset) / scale

    pairs, is_cross = neighbour_pairs(xn, set_ids, cfg.n_neighbours, cfg.cross_neighbours, temporal)
    perm = torch.randperm(len(pairs), generator=gen)
    n_test = int(round(cfg.holdout * len(pairs)))
    test_pairs, train_pairs = pairs[perm[:n_test]], pairs[perm[n_test:]]
    train_pairs = train_pairs[train_pairs[:, 0].argsort(stable=True)]

    centres = kmeans(xn, min(cfg.n_centres, n), cfg.kmeans_iter, gen)
    sigma2 = rbf_width(centres, cfg.width_scale)
    model = LSML(
        dim,
        d,
        len(centres),
        n,
        cfg.constant_feature,
        dtype=dtype,
        n_neighbours=cfg.n_neighbours,
        cross_neighbours=cfg.cross_neighbours,
    )
    with torch.no_grad():
        model.centres.copy_(centres)
        model.sigma2.copy_(sigma2)
        model.offset.copy_(offset)
        model.scale.copy_(scale)
        model.anchors.copy_(x)

    a, b = xn[train_pairs[:, 0]], xn[train_pairs[:, 1]]
    delta = b - a  # (P, D)
    if not bool(delta.any()):
        raise InsufficientDataError(
            f"every training neighbour pair joins coincident points ({len(distinct)} distinct of "
            f"N={n}); deduplicate the data or raise n_neighbours={cfg.n_neighbours} above the "
            "number of copies of a point"
        )
    with torch.no_grad():
        phi = model._features_normalised((a + b) / 2)  # (P, F)
    n_feat = phi.shape[1]
    r = cfg.n_restarts

    if cfg.init == "pca":
        frames = local_pca_frames(xn, adjacency(train_pairs, n), d)  # (N, D, d)
        phi_pts = model._features_normalised(xn)  # (N, F)
        lhs = phi_pts.T @ phi_pts + 1e-6 * torch.eye(n_feat, dtype=dtype)
        w = _cholesky_solve(lhs, phi_pts.T @ frames.reshape(n, dim * d))  # (F, D*d)
        base = w.T.reshape(dim, d, n_feat)
        noise = torch.randn(r, dim, d, n_feat, generator=gen, dtype=dtype)
        noise[0] = 0
        theta = base[None] + cfg.init_noise * base.std() * noise
    else:
        theta = torch.randn(r, dim, d, n_feat, generator=gen, dtype=dtype) / n_feat**0.5

    gram = phi.T @ phi / len(phi) + 1e-8 * torch.eye(n_feat, dtype=dtype)
    chol = torch.linalg.cholesky(gram)  # (F, F) lower, G = L L^T
    history: list[list[float]] = [[] for _ in range(r)]
    bar = tqdm(range(cfg.n_iter), desc="LSML", disable=not progress, leave=False)
    for _ in bar:
        with torch.no_grad():
            hbar = torch.einsum("Rrck,pk->Rprc", theta, phi)
            eps = _eps_step(hbar, delta, cfg.lam_eps)
        if cfg.theta_solver == "ridge":
            theta = _ridge_theta(phi, delta, eps, cfg.lam_theta)
        else:
            # Adam on psi = theta L (G = L L^T the feature Gram): the same objective in
            # whitened coordinates, where its Hessian is far better conditioned.
            with torch.enable_grad():  # also when the caller disabled autograd globally
                psi = (theta @ chol).clone().requires_grad_(True)
                opt = torch.optim.Adam([psi], lr=cfg.adam_lr)
                for _ in range(cfg.adam_steps):
                    opt.zero_grad(set_to_none=True)
                    th = torch.linalg.solve_triangular(chol, psi, upper=False, left=False)
                    _objective(th, phi, delta, eps, cfg).sum().backward()
                    opt.step()
            theta = torch.linalg.solve_triangular(chol, psi.detach(), upper=False, left=False)
        with torch.no_grad():
            theta = _balance(theta, eps, cfg)
            hbar = torch.einsum("Rrck,pk->Rprc", theta, phi)
            eps = _eps_step(hbar, delta, cfg.lam_eps)
            obj = _objective(theta, phi, delta, eps, cfg)
        for i, v in enumerate(obj.tolist()):
            history[i].append(v)
        if progress:
            bar.set_postfix(best=min(obj.tolist()))

    with torch.no_grad():
        hbar = torch.einsum("Rrck,pk->Rprc", theta, phi)
        eps = _eps_step(hbar, delta, cfg.lam_eps)
        final = _objective(theta, phi, delta, eps, cfg)
        finite = torch.isfinite(final)
        if not bool(finite.any()):
            raise InvalidArgumentError(
                "LSML training diverged in every restart (objective not finite)"
            )
        best = int(torch.where(finite, final, torch.inf).argmin())
        model.theta.copy_(theta[best])
        train_err = pair_error(model, x, train_pairs)
        test_err = pair_error(model, x, test_pairs)
    report = TrainingReport(
        loss_history=history,
        best_restart=best,
        train_error=train_err,
        heldout_error=test_err,
        n_pairs=len(train_pairs),
        n_cross_pairs=int(is_cross[perm[n_test:]].sum()),
        n_heldout=n_test,
        sigma2=float(sigma2),
        neighbour_scale=float(scale),
        time_s=time.perf_counter() - t0,
        config=cfg,
    )
    return model, report


def training_key(data, config: LSMLConfig | None = None, dtype=torch.float64) -> str:
    """A key that changes whenever :func:`fit_lsml` could train a different model.

    It covers the data (values after conversion to ``dtype``, trajectory ids, whether it is a
    list of trajectories), every field of the config, the dtype, the source of torchmanifold,
    the torch version and CPU capability, the training thread policy (:data:`TRAINING_THREADS`)
    and the numerics (:mod:`torchmanifold.numerics`: the pinned variables, and in native mode the
    CPU model too, since MKL picks its code path by vendor). Use it to key caches of trained
    models.

    Args:
        data: as for :func:`fit_lsml`.
        config: as for :func:`fit_lsml` (``None`` means ``LSMLConfig()``).
        dtype: as for :func:`fit_lsml`.

    Returns:
        A 64-character hexadecimal sha256 digest.
    """
    cfg = config or LSMLConfig()
    x, ids, temporal = stack_data(data, dtype)
    h = hashlib.sha256(b"torchmanifold.training_key/1\0")
    parts = {
        "config": asdict(cfg),
        "dtype": str(dtype),
        "shape": list(x.shape),
        "temporal": temporal,
        "torch": torch.__version__,
        "cpu": torch.backends.cpu.get_cpu_capability(),
        "threads": TRAINING_THREADS,
        "numerics": _numerics_key(),
    }
    h.update(json.dumps(parts, sort_keys=True).encode())
    h.update(x.contiguous().numpy().tobytes())
    h.update(ids.contiguous().numpy().tobytes())
    h.update(_source_digest().encode())
    return h.hexdigest()


def _numerics_key() -> dict:
    """What of :func:`torchmanifold.numerics.describe` can change a trained model."""
    from .numerics import describe

    d = describe()
    key = {"mode": d["mode"], "variables": d["variables"]}
    if d["mode"] != "pinned":
        key["cpu"] = d["cpu"]
    return key


def _source_digest(package: Path | None = None) -> str:
    """sha256 of torchmanifold's Python sources (or of ``package``'s), subpackages included
    (relative paths and contents, sorted by path)."""
    return _installed_source_digest() if package is None else _digest_tree(package)


@functools.cache
def _installed_source_digest() -> str:
    """The installed sources cannot change within a process: hash them once."""
    return _digest_tree(Path(__file__).parent)


def _digest_tree(root: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()
