"""The experiments' cache of trained manifolds: one checkpoint per training key, verified on load.

A model is stored as ``<cache_dir>/<name>-<key[:16]>.safetensors`` where ``key`` is
:func:`torchmanifold.training_key` of the training data and :class:`~torchmanifold.LSMLConfig`
(it covers the data, every config field, the dtype, torchmanifold's source including
``compiled/``, the torch version, the CPU capability and the training thread policy). Its
metadata holds the full key, the LSML config, the robot and a summary of the training.

A cached file is used only when :func:`torchmanifold.load` accepts it (header, checksum and
values verified: a bit flip or a truncation raises :class:`~torchmanifold.CheckpointError`) and
its metadata names the same key and carries a training summary. Anything else (a damaged file,
a checkpoint of another program, a key mismatch) is reported with a logged warning
(``robots.experiments.cache``) and the model is retrained and written again, atomically (a
temporary file renamed over the old one), so a killed run never leaves a partial model.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import asdict
from pathlib import Path

import torch

import torchmanifold
from torchmanifold import CheckpointError, LSMLConfig

log = logging.getLogger(__name__)

FORMAT = "robots.experiments.cache/1"


def fit_summary(rep) -> dict:
    """The JSON summary of a :class:`torchmanifold.TrainingReport` kept beside a model."""
    return {
        "heldout_error": rep.heldout_error,
        "train_error": rep.train_error,
        "n_pairs": rep.n_pairs,
        "n_cross_pairs": rep.n_cross_pairs,
        "time_s": rep.time_s,
    }


def cache_path(cache_dir: str | os.PathLike, name: str, key: str) -> Path:
    """The checkpoint path of a model named ``name`` (a task) with training key ``key``."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "model"
    return Path(cache_dir) / f"{safe}-{key[:16]}.safetensors"


def _check_cached(path: Path, key: str, robot: str | None) -> tuple[torchmanifold.LSML, dict] | str:
    """The cached model and its training summary, or why the file cannot be used."""
    try:
        model = torchmanifold.load(path)
        meta = torchmanifold.read_metadata(path)
    except CheckpointError as e:
        return f"damaged checkpoint ({e})"
    extra = meta.get("extra")
    if not isinstance(extra, dict) or extra.get("format") != FORMAT:
        return "a checkpoint not written by this cache (foreign metadata)"
    if extra.get("training_key") != key:
        return "a checkpoint of another training key"
    if robot is not None and extra.get("robot", robot) != robot:
        return f"a checkpoint of the robot {extra.get('robot')!r}, not {robot!r}"
    training = extra.get("training")
    if not isinstance(training, dict):
        return "a checkpoint without its training summary"
    return model, training


def load_or_train(
    cache_dir: str | os.PathLike,
    name: str,
    trajectories: list[torch.Tensor],
    lsml: LSMLConfig | None = None,
    robot: str | None = None,
) -> tuple[torchmanifold.LSML, dict, Path]:
    """The model trained on ``trajectories`` with ``lsml``: from the cache, or trained and cached.

    Args:
        cache_dir: the cache folder (created if missing).
        name: the model's name in the file name (the task).
        trajectories: list of (T_i, D) float64 tensors, as given to :func:`fit_lsml`.
        lsml: the training settings (default ``LSMLConfig()``).
        robot: the registered robot the trajectories are of, kept in the checkpoint's
            metadata (``extra["robot"]``); a cached model of another robot is retrained.

    Returns:
        The model, a training summary (``heldout_error``, ``train_error``, ``n_pairs``,
        ``n_cross_pairs``, ``time_s``, ``key``, ``cached``, and ``retrained`` with the reason
        when an unusable cached file was replaced) and the checkpoint's path.
    """
    lsml = lsml or LSMLConfig()
    key = torchmanifold.training_key(trajectories, lsml)
    path = cache_path(cache_dir, name, key)
    reason = None
    if path.exists() or path.is_symlink():
        got = _check_cached(path, key, robot)
        if isinstance(got, tuple):
            model, training = got
            return model, dict(training, key=key, cached=True), path
        reason = got
        log.warning("model cache: %s is %s; retraining", path, reason)
    model, rep = torchmanifold.fit_lsml(trajectories, lsml)
    training = fit_summary(rep)
    if path.is_symlink():
        path.unlink()  # never write through a link planted in the cache
    extra = {"format": FORMAT, "task": name, "training_key": key, "training": training,
             "lsml": asdict(lsml)}  # fmt: skip
    if robot is not None:
        extra["robot"] = robot
    torchmanifold.save(model, path, extra=extra)  # atomic: temporary file, then rename
    training = dict(training, key=key, cached=False)
    if reason is not None:
        training["retrained"] = reason
    return model, training, path


__all__ = ["load_or_train", "cache_path", "FORMAT"]
