"""Checkpoints of LSML models: tensors in safetensors, configuration in JSON metadata, no pickle."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from .exceptions import CheckpointError
from .lsml import LSML

FORMAT = "torchmanifold.lsml"
FORMAT_VERSION = 1
_TENSORS = ("theta", "centres", "sigma2", "offset", "scale", "anchors")


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` (with the usual
    umask permissions), on failure it is deleted and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save(model: LSML, path: str | os.PathLike, extra: dict[str, Any] | None = None) -> Path:
    """Write a checkpoint atomically (a temporary file in the same folder, then a rename).

    Args:
        model: the model to save.
        path: destination file (conventionally ``*.safetensors``).
        extra: JSON-serialisable metadata kept beside the model (e.g. the training config).

    Returns:
        The path written.
    """
    path = Path(path)
    meta = {
        "format": FORMAT,
        "format_version": str(FORMAT_VERSION),
        "class": type(model).__name__,
        "config": json.dumps(
            {
                "ambient_dim": model.ambient_dim,
                "manifold_dim": model.manifold_dim,
                "n_centres": model.n_centres,
                "n_anchors": int(model.anchors.shape[0]),
                "constant_feature": model.constant_feature,
                "dtype": str(model.theta.dtype).removeprefix("torch."),
            }
        ),
        "extra": json.dumps(extra or {}),
    }
    state = model.state_dict()
    tensors = {k: state[k].detach().contiguous().clone() for k in _TENSORS}
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=meta)
    return path


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The checkpoint's metadata (config and extra decoded from JSON), after format checks."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {str(path)!r} does not exist")
    try:
        from safetensors import safe_open

        with safe_open(str(path), framework="pt") as f:
            meta = dict(f.metadata() or {})
    except (SafetensorError, OSError, ValueError) as e:
        raise CheckpointError(f"{str(path)!r} is not a readable safetensors checkpoint: {e}") from e
    if meta.get("format") != FORMAT:
        raise CheckpointError(
            f"{str(path)!r} is not a torchmanifold LSML checkpoint (format={meta.get('format')!r}, "
            f"expected {FORMAT!r})"
        )
    try:
        version = int(meta["format_version"])
        config = json.loads(meta["config"])
        extra = json.loads(meta.get("extra", "{}"))
    except (KeyError, ValueError) as e:
        raise CheckpointError(f"{str(path)!r} has damaged metadata: {e}") from e
    if version > FORMAT_VERSION:
        raise CheckpointError(
            f"{str(path)!r} has format_version {version}, newer than this torchmanifold reads "
            f"(<= {FORMAT_VERSION}); upgrade torchmanifold"
        )
    return {"format_version": version, "class": meta.get("class"), "config": config, "extra": extra}


def load(path: str | os.PathLike) -> LSML:
    """Rebuild an :class:`LSML` from a checkpoint and load its tensors strictly.

    Raises:
        CheckpointError: missing, damaged, truncated or foreign file, or a newer format version.
    """
    meta = read_metadata(path)
    cfg = meta["config"]
    if meta["class"] != "LSML":
        raise CheckpointError(f"{str(path)!r} holds class {meta['class']!r}, expected 'LSML'")
    try:
        tensors = load_file(str(path))
    except (SafetensorError, OSError, ValueError) as e:
        raise CheckpointError(f"{str(path)!r} is damaged or truncated: {e}") from e
    try:
        dtype = getattr(torch, cfg["dtype"])
        model = LSML(
            cfg["ambient_dim"],
            cfg["manifold_dim"],
            cfg["n_centres"],
            cfg["n_anchors"],
            cfg["constant_feature"],
            dtype=dtype,
        )
        model.load_state_dict(tensors, strict=True)
    except (KeyError, TypeError, RuntimeError, AttributeError) as e:
        raise CheckpointError(f"{str(path)!r} does not match its own config: {e}") from e
    for name, t in tensors.items():
        if not bool(torch.isfinite(t).all()):
            raise CheckpointError(f"{str(path)!r} has non-finite values in tensor {name!r}")
    return model
