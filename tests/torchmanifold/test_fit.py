"""Training: determinism, report contents, trajectory graphs, and the ridge reference solver."""

import torch

from torchmanifold import LSMLConfig, fit_lsml
from torchmanifold.datasets import Sphere
from torchmanifold.graph import neighbour_pairs
from torchmanifold.linalg import principal_angle_sin2


def _small(seed=0, **kw):
    cfg = LSMLConfig(n_centres=20, n_iter=10, n_restarts=2, seed=seed, **kw)
    return fit_lsml(Sphere(5, seed=0).sample(200, seed=1), cfg)


def test_same_seed_same_model():
    (m1, r1), (m2, r2) = _small(), _small()
    assert torch.equal(m1.theta, m2.theta)
    assert r1.loss_history == r2.loss_history


def test_different_seed_different_model():
    (m1, _), (m2, _) = _small(0), _small(1)
    assert not torch.equal(m1.theta, m2.theta)


def test_report_fields():
    model, rep = _small()
    assert len(rep.loss_history) == 2 and len(rep.loss_history[0]) == 10
    assert 0 <= rep.best_restart < 2
    assert rep.n_heldout > 0 and rep.heldout_error == rep.heldout_error  # not NaN
    assert rep.time_s > 0
    assert model.anchors.shape == (200, 5)


def test_best_restart_has_lowest_final_objective():
    _, rep = _small()
    finals = [h[-1] for h in rep.loss_history]
    assert rep.best_restart == min(range(len(finals)), key=finals.__getitem__)


def test_adam_approaches_the_ridge_reference():
    """Adam on the whitened parameters ends near the exact closed-form solution's objective."""
    x = Sphere(10, seed=0).sample(400, seed=1)
    _, adam = fit_lsml(x, LSMLConfig(n_restarts=1, n_iter=30))
    _, ridge = fit_lsml(x, LSMLConfig(n_restarts=1, n_iter=30, theta_solver="ridge"))
    a, r = adam.loss_history[0][-1], ridge.loss_history[0][-1]
    assert r <= a * 1.001
    assert a < 3 * r, (a, r)


def _trajectories(n_traj=3, n=150, gap=0.05):
    """Three arcs on a unit sphere in R^10, a few point spacings apart."""
    ds = Sphere(10, seed=0)
    t = torch.linspace(0, 1.5, n)
    out = []
    for i in range(n_traj):
        lat = (i - 1) * gap
        u = torch.stack(
            [
                t.cos() * torch.cos(torch.tensor(lat)),
                t.sin() * torch.cos(torch.tensor(lat)),
                torch.full_like(t, torch.sin(torch.tensor(lat))),
            ],
            1,
        )
        out.append(ds.points(u))
    return ds, out


def test_trajectory_graph_has_cross_pairs():
    ds, trajs = _trajectories()
    x = torch.cat(trajs)
    ids = torch.cat([torch.full((len(t),), i) for i, t in enumerate(trajs)])
    _, cross = neighbour_pairs(x / 0.01, ids, k=8, cross=2, temporal=True)
    _, plain = neighbour_pairs(x / 0.01, ids, k=8, cross=0, temporal=True)
    assert int(cross.sum()) > 3 * max(int(plain.sum()), 1)


def test_trajectory_input_constrains_across_direction():
    """With forced cross-trajectory neighbours, span H contains the across-trajectory step."""
    ds, trajs = _trajectories()
    model, rep = fit_lsml(trajs, LSMLConfig(n_centres=30))
    assert rep.n_cross_pairs > 0
    mid = torch.cat(trajs)[150 + 40 : 150 + 110]
    err = principal_angle_sin2(model.tangent_basis(mid), ds.tangent_basis(mid))
    assert err.mean() < 0.05, err.mean()


def test_model_dtype_follows_request():
    x = Sphere(5, seed=0).sample(100, seed=1)
    model, _ = fit_lsml(x, LSMLConfig(n_centres=10, n_iter=2, n_restarts=1), dtype=torch.float32)
    assert model.theta.dtype == torch.float32
    h = model(x[:3])
    assert h.shape == (3, 5, 2) and h.dtype == torch.float32


def test_training_works_with_autograd_disabled():
    with torch.no_grad():
        (m1, r1) = _small()
    (m2, r2) = _small()
    assert torch.equal(m1.theta, m2.theta)


def test_orthonormalize_is_the_same_basis_for_small_and_large_batches():
    from torchmanifold import orthonormalize

    h = torch.randn(600, 10, 2)
    large = orthonormalize(h)  # above 512 matrices (once a different algorithm)
    small = torch.cat([orthonormalize(h[i : i + 100]) for i in range(0, 600, 100)])
    torch.testing.assert_close(small, large, atol=1e-12, rtol=0)
    eye = torch.eye(2).expand(600, 2, 2)
    torch.testing.assert_close(large.transpose(1, 2) @ large, eye, atol=1e-12, rtol=0)
