"""Training is bit-identical under any torch thread count and in any process; training_key."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

import torchmanifold
import torchmanifold.fit as tfit
from torchmanifold import LSMLConfig, fit_lsml, training_key
from torchmanifold.datasets import Sphere

ROOT = Path(__file__).parents[2]
CFG = LSMLConfig(n_centres=20, n_iter=10, n_restarts=2)

# Small enough to be quick, large enough that unpinned training differs between 1 and 2 threads
# (measured: different theta with 1 and 2 threads before training pinned the count).
SCRIPT = """
import hashlib, json, sys
import torch
torch.set_num_threads(int(sys.argv[1]))
from torchmanifold import LSMLConfig, fit_lsml
from torchmanifold.datasets import Sphere
x = Sphere(5, seed=0).sample(200, seed=1)
model, rep = fit_lsml(x, LSMLConfig(n_centres=20, n_iter=10, n_restarts=2))
h = hashlib.sha256()
for name, t in sorted(model.state_dict().items()):
    h.update(name.encode() + t.numpy().tobytes())
print(json.dumps({"hash": h.hexdigest(), "threads": torch.get_num_threads(),
                  "loss": rep.loss_history}))
"""


def _digest(model) -> str:
    import hashlib

    h = hashlib.sha256()
    for name, t in sorted(model.state_dict().items()):
        h.update(name.encode() + t.numpy().tobytes())
    return h.hexdigest()


def test_bit_identical_under_1_2_4_threads_in_fresh_processes():
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env["PYTHONPATH"] = str(ROOT)
    procs = {
        n: subprocess.Popen(
            [sys.executable, "-c", SCRIPT, str(n)], env=env, stdout=subprocess.PIPE, text=True
        )
        for n in (1, 2, 4)
    }
    out = {}
    for n, p in procs.items():
        stdout, _ = p.communicate(timeout=300)
        assert p.returncode == 0, (n, stdout)
        out[n] = json.loads(stdout)
    assert {n: o["threads"] for n, o in out.items()} == {1: 1, 2: 2, 4: 4}  # restored
    hashes = {n: o["hash"] for n, o in out.items()}
    assert len(set(hashes.values())) == 1, hashes
    model, rep = fit_lsml(Sphere(5, seed=0).sample(200, seed=1), CFG)  # and in this process
    assert _digest(model) == hashes[1]
    assert rep.loss_history == out[1]["loss"]


def test_thread_count_pinned_during_training_and_restored(monkeypatch):
    seen = []
    kmeans = tfit.kmeans

    def spy(*args, **kwargs):
        seen.append(torch.get_num_threads())
        return kmeans(*args, **kwargs)

    monkeypatch.setattr(tfit, "kmeans", spy)
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(3)
        fit_lsml(Sphere(5, seed=0).sample(60, seed=1), LSMLConfig(n_centres=8, n_iter=1))
        assert seen == [tfit.TRAINING_THREADS]
        assert torch.get_num_threads() == 3
        with pytest.raises(torchmanifold.InsufficientDataError):  # raised inside training
            fit_lsml(torch.ones(30, 5))
        assert torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)


# -- training_key -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cloud():
    return Sphere(5, seed=0).sample(50, seed=1)


def test_key_is_stable(cloud):
    k = training_key(cloud, CFG)
    assert k == training_key(cloud.clone(), LSMLConfig(n_centres=20, n_iter=10, n_restarts=2))
    assert len(k) == 64 and int(k, 16) >= 0
    assert training_key(cloud) == training_key(cloud, LSMLConfig())


def test_key_changes_with_everything_that_changes_the_model(cloud, monkeypatch):
    base = training_key(cloud, CFG)
    nudged = cloud.clone()
    nudged[7, 3] = torch.nextafter(nudged[7, 3], torch.tensor(2.0, dtype=torch.float64))
    variants = {
        "one ulp of data": training_key(nudged, CFG),
        "seed": training_key(cloud, LSMLConfig(n_centres=20, n_iter=10, n_restarts=2, seed=1)),
        "a float field": training_key(
            cloud, LSMLConfig(n_centres=20, n_iter=10, n_restarts=2, adam_lr=2e-3)
        ),
        "dtype": training_key(cloud, CFG, dtype=torch.float32),
        "split into trajectories": training_key([cloud[:25], cloud[25:]], CFG),
        "one trajectory": training_key([cloud], CFG),
    }
    monkeypatch.setattr(tfit, "TRAINING_THREADS", 2)
    variants["thread policy"] = training_key(cloud, CFG)
    monkeypatch.undo()
    monkeypatch.setattr(torch, "__version__", "0.0.0")
    variants["torch version"] = training_key(cloud, CFG)
    monkeypatch.undo()
    monkeypatch.setattr(tfit, "_source_digest", lambda: "edited")
    variants["source"] = training_key(cloud, CFG)
    monkeypatch.undo()
    assert training_key(cloud, CFG) == base
    same = [name for name, k in variants.items() if k == base]
    assert not same, same
    assert len(set(variants.values())) == len(variants)


def test_source_digest_covers_every_module(tmp_path):
    pkg = tmp_path / "torchmanifold"
    shutil.copytree(
        Path(torchmanifold.__file__).parent, pkg, ignore=shutil.ignore_patterns("__pycache__")
    )
    assert tfit._source_digest(pkg) == tfit._source_digest()
    for name in ("snake.py", "fit.py", "__init__.py"):
        f = pkg / name
        text = f.read_bytes()
        f.write_bytes(text + b"\n")
        assert tfit._source_digest(pkg) != tfit._source_digest(), name
        f.write_bytes(text)
    (pkg / "_sub").mkdir()
    (pkg / "_sub" / "kernels.py").write_text("X = 1\n")  # a subpackage counts too
    assert tfit._source_digest(pkg) != tfit._source_digest()
