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
