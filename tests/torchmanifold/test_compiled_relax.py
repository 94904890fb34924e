"""The compiled snake's batched relaxation (all interior points of a sweep side by side) returns
the per-point relaxation's path, length and iteration count bit for bit."""

from pathlib import Path

import numpy as np
import pytest
import torch

import torchmanifold
from torchmanifold import LSML, ProjectionConfig, SnakeConfig
from torchmanifold.compiled import CompiledManifold

pytestmark = pytest.mark.skipif(not CompiledManifold.available(), reason="numba not installed")

DATA = Path(__file__).parents[1] / "data"


def _constant_feature_model() -> LSML:
    """A small random LSML with the constant feature (D=4, d=2, K=6): its arithmetic, not its
    fit, is under test."""
    gen = torch.Generator().manual_seed(3)
    model = LSML(4, 2, 6, 12, constant_feature=True)
    with torch.no_grad():
        model.theta.copy_(torch.randn(model.theta.shape, generator=gen, dtype=torch.float64))
        model.centres.copy_(torch.randn(6, 4, generator=gen, dtype=torch.float64))
        model.anchors.copy_(torch.randn(12, 4, generator=gen, dtype=torch.float64))
        model.sigma2.fill_(2.0)
    return model


def _bits(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("which", ["kick", "circle", "constant"])
@pytest.mark.parametrize("inline_exp", [None, False])
@pytest.mark.parametrize("rtol", [1e-4, 1e-300])
def test_batched_relaxation_is_the_per_point_one_bit_for_bit(which, inline_exp, rtol):
    """Snakes of 3, 7 and 16 points (1, 5 and 14 interior points: not all a multiple of the
    SIMD width) between far and near ends (interior points within 1e-4 of each other), and
    from a point to itself, relaxed both ways, with mRRT's rtol and with all n_iter sweeps
    (rtol 1e-300)."""
    if which == "constant":
        model = _constant_feature_model()
    else:
        name = "mrrt_kick_model" if which == "kick" else "lsml_v1_circle"
        model = torchmanifold.load(DATA / f"{name}.safetensors")
    snake = SnakeConfig(rtol=rtol, n_iter=100 if rtol > 1e-300 else 12)
    cm = CompiledManifold(model, ProjectionConfig(max_step=0.25), snake, inline_exp)
    nb, anchors = cm._nb, cm._anchors
    rng = np.random.default_rng(11)
    far = int(np.argmax(((anchors - anchors[0]) ** 2).sum(1)))
    ends = [(anchors[0], anchors[far]), (anchors[0], anchors[3]), (anchors[1], anchors[1])]
    near = anchors[2] + 1e-3 * rng.standard_normal(anchors.shape[1])
    ends.append((anchors[2], near))
    relaxed = 0
    for n_points in (3, 7, 16):
        s = np.linspace(0.0, 1.0, n_points)
        for a, b in ends:
            args = (a, b, s, anchors, cm._anchor_cols, *cm._model, cm._pcfg, cm._scfg)
            path, length, iters = nb.snake(*args)
            ref_path, ref_length, ref_iters = nb.snake(*args, True)
            assert iters == ref_iters
            assert _bits(length) == _bits(ref_length)
            assert np.array_equal(_bits(path), _bits(ref_path))
            relaxed += iters > 1
    assert relaxed >= 2  # the bases of later sweeps (not only the projections') were compared


def test_batched_kernels_are_cached_on_disk_and_strict():
    """The batched kernels, as the per-point ones: machine code cached on disk, no fastmath."""
    from numba.core.registry import CPUDispatcher

    from torchmanifold.compiled import _relax

    kernels = [f for f in vars(_relax).values() if isinstance(f, CPUDispatcher)]
    assert len(kernels) >= 5
    for f in kernels:
        assert type(f._cache).__name__ != "NullCache", f"{f.__name__} is not cached"
        assert not f.targetoptions.get("fastmath"), f"{f.__name__} uses fastmath"
