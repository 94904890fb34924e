"""Checkpoints: round trip, atomic writes, and clear errors for bad files."""

import json
from pathlib import Path

import pytest
import torch
from safetensors.torch import save_file

from torchmanifold import CheckpointError, load, read_metadata, save
from torchmanifold.io import FORMAT_VERSION
from torchmanifold.testing import assert_close

DATA = Path(__file__).parents[1] / "data"


def test_round_trip_identical_outputs(tmp_path, sphere, sphere_model):
    path = save(sphere_model, tmp_path / "m.safetensors", extra={"note": "test"})
    loaded = load(path)
    x = sphere.sample(20, seed=2)
    assert torch.equal(loaded(x), sphere_model(x))
    assert torch.equal(loaded.anchors, sphere_model.anchors)
    assert read_metadata(path)["extra"] == {"note": "test"}


def test_save_leaves_no_temporary_files(tmp_path, sphere_model):
    save(sphere_model, tmp_path / "m.safetensors")
    assert [p.name for p in tmp_path.iterdir()] == ["m.safetensors"]


def test_failed_save_keeps_the_old_file(tmp_path, sphere_model):
    path = save(sphere_model, tmp_path / "m.safetensors")
    before = path.read_bytes()
    with pytest.raises(TypeError):
        save(sphere_model, path, extra={"bad": object()})
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.safetensors"]


def test_truncated_file_rejected(tmp_path, sphere_model):
    path = save(sphere_model, tmp_path / "m.safetensors")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="damaged or truncated|not a readable"):
        load(path)


def test_garbage_file_rejected(tmp_path):
    path = tmp_path / "junk.safetensors"
    path.write_bytes(b"\x00\x01not a checkpoint at all")
    with pytest.raises(CheckpointError, match="not a readable safetensors"):
        load(path)


def test_missing_file_rejected(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        load(tmp_path / "nope.safetensors")


def test_foreign_safetensors_rejected(tmp_path):
    path = tmp_path / "foreign.safetensors"
    save_file({"w": torch.zeros(3)}, str(path), metadata={"format": "someone.else"})
    with pytest.raises(CheckpointError, match="not a torchmanifold LSML checkpoint"):
        load(path)


def _rewrite_meta(src: Path, dst: Path, **changes):
    from safetensors import safe_open

    with safe_open(str(src), framework="pt") as f:
        meta = dict(f.metadata())
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    meta.update(changes)
    save_file(tensors, str(dst), metadata=meta)
    return dst


def test_newer_format_rejected(tmp_path, sphere_model):
    src = save(sphere_model, tmp_path / "m.safetensors")
    dst = _rewrite_meta(src, tmp_path / "new.safetensors", format_version=str(FORMAT_VERSION + 1))
    with pytest.raises(CheckpointError, match="newer than this torchmanifold reads"):
        load(dst)


def test_config_mismatch_rejected(tmp_path, sphere_model):
    src = save(sphere_model, tmp_path / "m.safetensors")
    cfg = dict(read_metadata(src)["config"])
    cfg["n_centres"] += 1
    dst = _rewrite_meta(src, tmp_path / "bad.safetensors", config=json.dumps(cfg))
    with pytest.raises(CheckpointError, match="does not match its own config"):
        load(dst)


def test_format_version_1_checkpoint_still_loads():
    """A small checkpoint written by format version 1 (tests/data) keeps loading."""
    model = load(DATA / "lsml_v1_circle.safetensors")
    assert model.ambient_dim == 3 and model.manifold_dim == 1
    x = torch.tensor([[1.0, 0.0, 0.0]])
    expected = torch.tensor(json.loads((DATA / "lsml_v1_circle.json").read_text())["H_at_e1"])
    assert_close(model(x)[0], expected, atol=1e-12)


# -- format 2: training graph, checksum, and fault injection -----------------------------------


def _rewrite(src: Path, dst: Path, rehash: bool = True, tensors=None, **meta_changes):
    """Copy a checkpoint with changed metadata and tensors; with ``rehash`` the sha256 is
    recomputed, as a consistent but wrong writer would, so that the later checks are reached."""
    from safetensors import safe_open

    from torchmanifold.io import _checksum

    with safe_open(str(src), framework="pt") as f:
        meta = dict(f.metadata())
        data = {k: f.get_tensor(k) for k in f.keys()}
    meta.update(meta_changes)
    data.update(tensors or {})
    if rehash:
        meta["sha256"] = _checksum(meta["config"], meta["extra"], data)
    save_file(data, str(dst), metadata=meta)
    return dst


def _with_config(src: Path, dst: Path, **changes):
    cfg = {**read_metadata(src)["config"], **changes}
    return _rewrite(src, dst, config=json.dumps(cfg))


@pytest.fixture
def small_ckpt(tmp_path):
    from torchmanifold import LSMLConfig, fit_lsml
    from torchmanifold.datasets import Circle

    x = Circle(3, seed=0).sample(40, seed=1)
    cfg = LSMLConfig(manifold_dim=1, n_centres=6, n_iter=2, n_restarts=1, n_neighbours=5)
    model, _ = fit_lsml(x, cfg)
    return save(model, tmp_path / "small.safetensors", extra={"k": 1})


def test_format_version_is_2():
    assert FORMAT_VERSION == 2


def test_round_trip_keeps_the_training_graph(small_ckpt):
    model = load(small_ckpt)
    assert (model.n_neighbours, model.cross_neighbours) == (5, 2)
    assert read_metadata(small_ckpt)["config"]["n_neighbours"] == 5


def test_format_1_checkpoint_gets_the_old_default_graph():
    assert read_metadata(DATA / "lsml_v1_circle.safetensors")["format_version"] == 1
    model = load(DATA / "lsml_v1_circle.safetensors")
    assert (model.n_neighbours, model.cross_neighbours) == (8, 2)
    assert read_metadata(DATA / "lsml_v1_circle.safetensors")["config"]["n_neighbours"] == 8


def test_header_checked_before_the_model_is_built(tmp_path, small_ckpt, monkeypatch):
    """A small file whose config claims 2**26 anchors is refused before anything is allocated."""
    import torchmanifold.io as tio

    def no_model(*args, **kwargs):
        raise AssertionError(f"LSML built before the header was checked: {args}")

    bomb = _with_config(small_ckpt, tmp_path / "bomb.safetensors", n_anchors=2**26)
    assert bomb.stat().st_size < 8192
    monkeypatch.setattr(tio, "LSML", no_model)
    with pytest.raises(
        CheckpointError, match=r"tensor 'anchors' is F64 \(40, 3\), the config says"
    ):
        load(bomb)


@pytest.mark.parametrize("name, value", [("scale", 0.0), ("sigma2", -1.0), ("sigma2", 0.0)])
def test_non_positive_scale_or_width_rejected(tmp_path, small_ckpt, name, value):
    dst = _rewrite(
        small_ckpt, tmp_path / "bad.safetensors", tensors={name: torch.tensor(value).double()}
    )
    with pytest.raises(CheckpointError, match=rf"{name} = {value}; it must be > 0"):
        load(dst)


def test_dtype_mismatch_rejected(tmp_path, small_ckpt):
    from safetensors.torch import load_file

    half = {k: v.half() for k, v in load_file(str(small_ckpt)).items()}
    dst = _rewrite(small_ckpt, tmp_path / "half.safetensors", tensors=half)
    with pytest.raises(CheckpointError, match="is F16 .* the config says F64"):
        load(dst)


@pytest.mark.parametrize("dtype", ["float16", "load", "Tensor", 64])
def test_dtype_string_is_whitelisted(tmp_path, small_ckpt, dtype):
    dst = _with_config(small_ckpt, tmp_path / "dt.safetensors", dtype=dtype)
    with pytest.raises(CheckpointError, match=r"dtype must be one of \('float32', 'float64'\)"):
        load(dst)


@pytest.mark.parametrize(
    "changes, pattern",
    [
        (dict(manifold_dim=3), r"manifold_dim must satisfy 1 <= d < D=3; got d=3"),
        (dict(manifold_dim=0), r"manifold_dim must be an integer >= 1; got 0"),
        (dict(n_neighbours=0), r"n_neighbours must be an integer >= 1; got 0"),
        (dict(n_centres="6"), r"n_centres must be an integer >= 1; got '6'"),
        (dict(constant_feature=1), r"constant_feature must be a bool; got 1"),
    ],
)
def test_bad_config_values_are_checkpoint_errors(tmp_path, small_ckpt, changes, pattern):
    """Errors of the config (e.g. d >= D, once a DimensionError) are CheckpointErrors."""
    dst = _with_config(small_ckpt, tmp_path / "cfg.safetensors", **changes)
    with pytest.raises(CheckpointError, match=pattern):
        load(dst)


def test_missing_config_field_rejected(tmp_path, small_ckpt):
    cfg = dict(read_metadata(small_ckpt)["config"])
    del cfg["n_anchors"]
    dst = _rewrite(small_ckpt, tmp_path / "cfg.safetensors", config=json.dumps(cfg))
    with pytest.raises(CheckpointError, match="lacks the field 'n_anchors'"):
        load(dst)


def test_directory_is_not_reported_missing(tmp_path):
    (tmp_path / "d.safetensors").mkdir()
    with pytest.raises(CheckpointError, match="is a directory"):
        load(tmp_path / "d.safetensors")
    with pytest.raises(CheckpointError, match="is a directory"):
        read_metadata(tmp_path / "d.safetensors")


def _data_start(path: Path) -> int:
    return 8 + int.from_bytes(path.read_bytes()[:8], "little")


@pytest.mark.parametrize("where", [0, 8 * 7, -8])
def test_flipped_tensor_bit_detected(tmp_path, small_ckpt, where):
    """One flipped mantissa bit (a finite, plausible value) fails the checksum."""
    raw = bytearray(small_ckpt.read_bytes())
    i = _data_start(small_ckpt) + where if where >= 0 else len(raw) + where
    raw[i] ^= 0x01
    bad = tmp_path / "flip.safetensors"
    bad.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match="fails its sha256 checksum"):
        load(bad)


def test_changed_config_or_extra_detected(tmp_path, small_ckpt):
    cfg = {**read_metadata(small_ckpt)["config"], "cross_neighbours": 3}
    dst = _rewrite(small_ckpt, tmp_path / "c.safetensors", rehash=False, config=json.dumps(cfg))
    with pytest.raises(CheckpointError, match="fails its sha256 checksum"):
        load(dst)
    dst = _rewrite(small_ckpt, tmp_path / "e.safetensors", rehash=False, extra='{"k": 2}')
    with pytest.raises(CheckpointError, match="fails its sha256 checksum"):
        load(dst)


def test_format_2_without_checksum_rejected(tmp_path, small_ckpt):
    from safetensors import safe_open

    with safe_open(str(small_ckpt), framework="pt") as f:
        meta = {k: v for k, v in f.metadata().items() if k != "sha256"}
        data = {k: f.get_tensor(k) for k in f.keys()}
    save_file(data, str(tmp_path / "n.safetensors"), metadata=meta)
    with pytest.raises(CheckpointError, match="no sha256 checksum"):
        load(tmp_path / "n.safetensors")


def test_saved_checksum_matches_the_tensors(small_ckpt):
    from safetensors import safe_open

    from torchmanifold.io import _checksum

    with safe_open(str(small_ckpt), framework="pt") as f:
        meta = f.metadata()
        data = {k: f.get_tensor(k) for k in f.keys()}
    assert meta["sha256"] == _checksum(meta["config"], meta["extra"], data)
    assert len(meta["sha256"]) == 64
