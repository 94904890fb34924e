"""The compiled kernels' faster forms give the answers of the plain forms bit for bit: the
inline exp is the C library's, the column scan is the row scan, and candidates the kernel no
longer relaxes could not have won."""

from pathlib import Path

import numpy as np
import pytest

import torchmanifold
from torchmanifold import ProjectionConfig, SnakeConfig
from torchmanifold.compiled import CompiledManifold

pytestmark = pytest.mark.skipif(not CompiledManifold.available(), reason="numba not installed")

DATA = Path(__file__).parents[1] / "data"
PROJ, SNAKE = ProjectionConfig(max_step=0.25), SnakeConfig(rtol=1e-4)  # mRRT's settings


@pytest.fixture(scope="module")
def kick():
    model = torchmanifold.load(DATA / "mrrt_kick_model.safetensors")
    with np.load(DATA / "mrrt_kick_queries.npz", allow_pickle=False) as f:
        queries = dict(f)
    return model, queries


@pytest.fixture(scope="module")
def form():
    """The form of the inline exp that equals this process's C library (this C library and
    these numerics), and the module."""
    from torchmanifold.compiled import _exp

    found = _exp.matching_form()
    if found == _exp.LIBM:
        pytest.skip("no inline exp form matches this C library (the kernels call it instead)")
    return found, _exp


def _bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)


def test_inline_exp_is_the_c_librarys_on_fresh_arguments(form):
    """Arguments the construction-time check never saw, dense where the kernels' lie."""
    f, e = form
    rng = np.random.default_rng(7)
    xs = np.concatenate([rng.uniform(-64.0, 0.0, 200_000), rng.uniform(-745.2, 709.8, 50_000)])
    assert e._mismatches(xs, f) == 0


def test_the_other_form_is_told_apart(form):
    """The check can tell the two forms apart: the one that does not match here fails it."""
    f, e = form
    other = e.PLAIN if f == e.FUSED else e.FUSED
    assert e._mismatches(e.check_arguments(), other) >= 10


def test_inline_exp_outside_its_main_range_is_the_c_librarys(form):
    tiny, big = 2.0**-54, 512.0
    xs = np.array(
        [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, tiny, -tiny, np.nextafter(tiny, 0)]
        + [big, -big, np.nextafter(big, 0), -np.nextafter(big, 0), 709.8, 710.0, -745.2, -746.0]
    )
    f, e = form
    assert e._mismatches(xs, f) == 0
    out, libm = np.empty_like(xs), np.empty_like(xs)
    e.exp_into(xs, out, f)
    e.exp_into(xs, libm, e.LIBM)
    assert np.array_equal(_bits(out), _bits(libm))


def test_a_mismatching_inline_exp_is_refused(kick, monkeypatch):
    from torchmanifold.compiled import _exp

    monkeypatch.setattr(_exp, "matching_form", lambda: _exp.LIBM)
    assert not CompiledManifold(kick[0], PROJ, SNAKE).inline_exp  # falls back to the C library
    with pytest.raises(torchmanifold.TorchManifoldError, match="inline_exp"):
        CompiledManifold(kick[0], PROJ, SNAKE, inline_exp=True)


def test_the_exp_path_does_not_change_any_answer(kick, form):
    """Inline exp or the C library's: the same projections, vertices, lengths and paths."""
    model, qs = kick
    fast = CompiledManifold(model, PROJ, SNAKE, inline_exp=True)
    libm = CompiledManifold(model, PROJ, SNAKE, inline_exp=False)
    assert fast.inline_exp and not libm.inline_exp
    for x in qs["project_x"][::6]:
        (p, ok, it), (p2, ok2, it2) = fast.project(x), libm.project(x)
        assert np.array_equal(_bits(p), _bits(p2)) and (ok, it) == (ok2, it2)
    for k in range(0, len(qs["nearest_query"]), 10):
        off, m = int(qs["nearest_offset"][k]), int(qs["nearest_m"][k])
        q, nodes = qs["nearest_query"][k], qs["nodes"][off : off + m]
        (i, d, path), (i2, d2, path2) = fast.nearest(q, nodes), libm.nearest(q, nodes)
        assert (i, d) == (i2, d2) and np.array_equal(_bits(path), _bits(path2))


def test_column_scan_is_the_row_scan():
    """nearest_column over anchors.T equals nearest_row over the anchors, ties (first) and
    NaN rows (never nearest) included."""
    from torchmanifold.compiled import _numba

    rng = np.random.default_rng(3)
    rows = rng.normal(size=(300, 10))
    rows[[50, 120]] = rows[7]  # exact ties
    rows[9] = np.nan
    cols = np.ascontiguousarray(rows.T)
    queries = np.concatenate([rng.normal(size=(200, 10)), rows[[7, 50, 9, 0]] + 0.0])
    for x in queries:
        assert _numba.nearest_column(x, cols) == _numba.nearest_row(x, rows)
    assert (
        _numba.nearest_column(np.full(10, np.nan), cols)
        == 0
        == _numba.nearest_row(np.full(10, np.nan), rows)
    )


def test_nearest_returns_what_relaxing_every_bounded_candidate_returns(kick):
    """The kernel skips candidates whose chord exceeds the best length found; relaxing every
    candidate under the first snake's chord bound (the rule before) picks the same vertex,
    length and path."""
    model, qs = kick
    cm = CompiledManifold(model, PROJ, SNAKE)
    n_cand, skipped = SNAKE.n_candidates, 0
    for k in range(0, len(qs["nearest_query"]), 3):
        off, m = int(qs["nearest_offset"][k]), int(qs["nearest_m"][k])
        q, nodes = qs["nearest_query"][k], qs["nodes"][off : off + m]
        chord = np.sqrt(((q - nodes) ** 2).sum(1))
        order = np.argsort(chord, kind="mergesort")[: n_cand if 0 < n_cand < m else m]
        best_path, best = cm.snake(nodes[order[0]], q)
        bound, index = best, int(order[0])
        for i in order[1:]:
            if not chord[i] < bound:
                continue
            path, length = cm.snake(nodes[i], q)
            skipped += chord[i] > best
            if length < best:
                best_path, best, index = path, length, int(i)
        i, length, path = cm.nearest(q, nodes)
        assert (i, length) == (index, best) and np.array_equal(_bits(path), _bits(best_path))
    assert skipped > 0  # the recording has queries where the new rule skips a snake
