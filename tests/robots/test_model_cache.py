"""The experiments' model cache: keyed by the training key, and a damaged, truncated or foreign
cached file is detected, reported and retrained (fault injection)."""

import logging
import math
from dataclasses import replace

import pytest
import torch

import torchmanifold
from robots.experiments.cache import cache_path, load_or_train
from torchmanifold import LSMLConfig

CFG = LSMLConfig(manifold_dim=1, n_centres=8, n_iter=5, n_restarts=1)


def _circle(n: int = 40, phase: float = 0.0) -> list[torch.Tensor]:
    s = torch.linspace(0, 2 * math.pi, n, dtype=torch.float64) + phase
    return [torch.stack([s.cos(), s.sin(), 0.1 * s], 1)]


@pytest.fixture
def cached(tmp_path):
    model, training, path = load_or_train(tmp_path, "circle", _circle(), CFG)
    assert training["cached"] is False and path.is_file()
    return model, training, path


def _reload(tmp_path, caplog):
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="robots.experiments.cache"):
        return load_or_train(tmp_path, "circle", _circle(), CFG)


def _same(a, b) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


def test_second_call_loads_the_same_model(tmp_path, cached, caplog):
    model, _, path = cached
    again, training, path2 = _reload(tmp_path, caplog)
    assert training["cached"] is True and path2 == path and not caplog.records
    assert _same(again, model)
    assert training["key"] == torchmanifold.training_key(_circle(), CFG)


def test_key_covers_data_and_config(tmp_path, cached):
    _, _, path = cached
    other_data = load_or_train(tmp_path, "circle", _circle(phase=0.1), CFG)[2]
    other_cfg = load_or_train(tmp_path, "circle", _circle(), replace(CFG, seed=1))[2]
    assert len({path, other_data, other_cfg}) == 3


def _flip_tensor_bits(path):
    data = bytearray(path.read_bytes())
    header = int.from_bytes(data[:8], "little")
    start = 8 + header  # the tensor bytes
    for k in range(start + 7, len(data), 8):  # the sign byte of every float64
        data[k] ^= 0x80
    path.write_bytes(bytes(data))


@pytest.mark.parametrize(
    "damage",
    [
        pytest.param(_flip_tensor_bits, id="flipped-sign-bits"),
        pytest.param(
            lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]), id="truncated"
        ),  # fmt: skip
        pytest.param(lambda p: p.write_bytes(b""), id="empty"),
        pytest.param(lambda p: p.write_bytes(b"\x00" * 64), id="garbage"),
    ],
)
def test_damaged_cache_is_reported_and_retrained(tmp_path, cached, caplog, damage):
    model, _, path = cached
    damage(path)
    with pytest.raises(torchmanifold.CheckpointError):
        torchmanifold.load(path)  # the damage is real
    again, training, path2 = _reload(tmp_path, caplog)
    assert training["cached"] is False and "damaged checkpoint" in training["retrained"]
    assert any("retraining" in r.getMessage() for r in caplog.records)
    assert path2 == path and _same(again, model)  # retrained to the same model, rewritten
    assert load_or_train(tmp_path, "circle", _circle(), CFG)[1]["cached"] is True


def test_foreign_checkpoint_is_retrained_not_a_key_error(tmp_path, cached, caplog):
    model, _, path = cached
    torchmanifold.save(model, path, extra={"task": "circle"})  # valid, but no training record
    again, training, _ = _reload(tmp_path, caplog)
    assert training["cached"] is False and "foreign" in training["retrained"]
    assert any("foreign" in r.getMessage() for r in caplog.records)


def test_checkpoint_of_another_key_is_retrained(tmp_path, cached, caplog):
    _, _, path = cached
    other, _, other_path = load_or_train(tmp_path, "circle", _circle(phase=0.5), CFG)
    path.write_bytes(other_path.read_bytes())  # a valid cache file under the wrong name
    _, training, _ = _reload(tmp_path, caplog)
    assert training["cached"] is False and "another training key" in training["retrained"]


def test_a_planted_symlink_is_replaced_not_followed(tmp_path, cached, caplog):
    _, _, path = cached
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    path.unlink()
    path.symlink_to(victim)
    _, training, _ = _reload(tmp_path, caplog)
    assert training["cached"] is False
    assert victim.read_text() == "keep me" and not path.is_symlink() and path.is_file()


def test_writes_are_atomic_no_temporary_left(tmp_path, cached):
    _, _, path = cached
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


def test_cache_file_name_is_safe():
    p = cache_path("/c", "../../etc/passwd x", "ab" * 32)
    assert p.parent.as_posix() == "/c" and "/" not in p.name and p.name.endswith(".safetensors")
