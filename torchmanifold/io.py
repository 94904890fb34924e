"""Checkpoints of LSML models: tensors in safetensors, configuration in JSON metadata, no pickle.

Format versions:
    1: the model's shapes and dtype in ``config``.
    2: adds the training graph (``n_neighbours``, ``cross_neighbours``) to ``config`` and a
       ``sha256`` of the config, the extra metadata and every tensor's bytes. A version-1 file
       loads with the graph settings that everything used before they were stored, the
       :class:`LSMLConfig` defaults ``n_neighbours=8``, ``cross_neighbours=2``, and without a
       checksum to verify.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from ._validation import FLOAT_DTYPES, positive_int
from .exceptions import CheckpointError, TorchManifoldError
from .lsml import LSML

FORMAT = "torchmanifold.lsml"
FORMAT_VERSION = 2
_TENSORS = ("theta", "centres", "sigma2", "offset", "scale", "anchors")
#: Graph settings that a format-1 checkpoint (which did not store them) loads with.
V1_GRAPH_DEFAULTS = {"n_neighbours": 8, "cross_neighbours": 2}
_SAFETENSORS_DTYPES = {"float32": "F32", "float64": "F64"}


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


def _checksum(config: str, extra: str, tensors: dict[str, torch.Tensor]) -> str:
    """sha256 of the config and extra JSON strings and of each tensor's name, dtype, shape and
    bytes, in the fixed order of ``_TENSORS``."""
    h = hashlib.sha256()
    for text in (config, extra):
        h.update(text.encode() + b"\0")
    for name in _TENSORS:
        t = tensors[name].detach().cpu().contiguous()
        h.update(f"{name}:{str(t.dtype).removeprefix('torch.')}:{list(t.shape)}\0".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    return h.hexdigest()


def tensor_sha256(model: LSML) -> str:
    """SHA-256 of a model's tensors alone (names, dtypes, shapes and bytes, in checkpoint order):
    equal exactly when two models are bit-identical, whatever their files' metadata."""
    h = hashlib.sha256()
    state = model.state_dict()
    for name in _TENSORS:
        t = state[name].detach().cpu().contiguous()
        h.update(f"{name}:{str(t.dtype).removeprefix('torch.')}:{list(t.shape)}\0".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes())
    return h.hexdigest()


def save(model: LSML, path: str | os.PathLike, extra: dict[str, Any] | None = None) -> Path:
    """Write a checkpoint atomically (a temporary file in the same folder, then a rename).

    Args:
        model: the model to save (on any device; the file holds CPU tensors).
        path: destination file (conventionally ``*.safetensors``).
        extra: JSON-serialisable metadata kept beside the model (e.g. the training config).

    Returns:
        The path written.
    """
    path = Path(path)
    config = json.dumps(
        {
            "ambient_dim": model.ambient_dim,
            "manifold_dim": model.manifold_dim,
            "n_centres": model.n_centres,
            "n_anchors": int(model.anchors.shape[0]),
            "constant_feature": model.constant_feature,
            "dtype": str(model.theta.dtype).removeprefix("torch."),
            "n_neighbours": model.n_neighbours,
            "cross_neighbours": model.cross_neighbours,
        }
    )
    extra_json = json.dumps(extra or {})
    state = model.state_dict()
    tensors = {k: state[k].detach().cpu().contiguous().clone() for k in _TENSORS}
    meta = {
        "format": FORMAT,
        "format_version": str(FORMAT_VERSION),
        "class": type(model).__name__,
        "config": config,
        "extra": extra_json,
        "sha256": _checksum(config, extra_json, tensors),
    }
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata=meta)
    return path


def _open_checked(path: Path) -> tuple[dict[str, str], dict[str, tuple[list[int], str]]]:
    """The raw metadata and the header's (shape, safetensors dtype) per tensor, without reading
    any tensor data."""
    if path.is_dir():
        raise CheckpointError(f"checkpoint {str(path)!r} is a directory, not a checkpoint file")
    if not path.exists():
        raise CheckpointError(f"checkpoint {str(path)!r} does not exist")
    if not path.is_file():
        raise CheckpointError(f"checkpoint {str(path)!r} is not a regular file")
    try:
        from safetensors import safe_open

        with safe_open(str(path), framework="pt") as f:
            meta = dict(f.metadata() or {})
            header = {}
            for k in f.keys():
                sl = f.get_slice(k)
                header[k] = (list(sl.get_shape()), str(sl.get_dtype()))
    except (SafetensorError, OSError, ValueError, RuntimeError) as e:
        raise CheckpointError(f"{str(path)!r} is not a readable safetensors checkpoint: {e}") from e
    return meta, header


def _parse_metadata(path: Path, meta: dict[str, str]) -> dict[str, Any]:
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
    if not isinstance(config, dict) or not isinstance(extra, dict):
        raise CheckpointError(
            f"{str(path)!r} has damaged metadata: config and extra must be objects"
        )
    if version > FORMAT_VERSION:
        raise CheckpointError(
            f"{str(path)!r} has format_version {version}, newer than this torchmanifold reads "
            f"(<= {FORMAT_VERSION}); upgrade torchmanifold"
        )
    if version < 1:
        raise CheckpointError(f"{str(path)!r} has an invalid format_version {version}")
    if version == 1:
        config = {**V1_GRAPH_DEFAULTS, **config}
    return {"format_version": version, "class": meta.get("class"), "config": config, "extra": extra}


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The checkpoint's metadata (config and extra decoded from JSON), after format checks.

    A format-1 file's config gets the graph settings of :data:`V1_GRAPH_DEFAULTS`.
    """
    path = Path(path)
    meta, _ = _open_checked(path)
    return _parse_metadata(path, meta)


def _validated_config(path: Path, cfg: dict[str, Any]) -> dict[str, Any]:
    """The config's values type- and range-checked; the tensor shapes they imply."""
    try:
        dim = positive_int("ambient_dim", cfg["ambient_dim"])
        d = positive_int("manifold_dim", cfg["manifold_dim"])
        k = positive_int("n_centres", cfg["n_centres"])
        n = positive_int("n_anchors", cfg["n_anchors"])
        positive_int("n_neighbours", cfg["n_neighbours"])
        positive_int("cross_neighbours", cfg["cross_neighbours"], minimum=0)
        cf = cfg["constant_feature"]
        dtype = cfg["dtype"]
    except KeyError as e:
        raise CheckpointError(f"{str(path)!r} config lacks the field {e}") from e
    except TorchManifoldError as e:
        raise CheckpointError(f"{str(path)!r} has a bad config value: {e}") from e
    if not isinstance(cf, bool):
        raise CheckpointError(f"{str(path)!r} config: constant_feature must be a bool; got {cf!r}")
    if not isinstance(dtype, str) or dtype not in FLOAT_DTYPES:
        raise CheckpointError(
            f"{str(path)!r} config: dtype must be one of {tuple(FLOAT_DTYPES)}; got {dtype!r}"
        )
    if not d < dim:
        raise CheckpointError(
            f"{str(path)!r} config: manifold_dim must satisfy 1 <= d < D={dim}; got d={d}"
        )
    return {
        "theta": [dim, d, k + int(cf)],
        "centres": [k, dim],
        "sigma2": [],
        "offset": [dim],
        "scale": [],
        "anchors": [n, dim],
    }


def load(path: str | os.PathLike) -> LSML:
    """Rebuild an :class:`LSML` from a checkpoint and load its tensors strictly.

    The header (tensor names, shapes and dtypes) is checked against the config before any
    tensor is read or any model is allocated, the checksum (format 2) is verified, and the
    values are checked: finite, ``scale > 0`` and ``sigma2 > 0``. A format-1 file loads with the
    graph settings of :data:`V1_GRAPH_DEFAULTS` and without a checksum.

    Raises:
        CheckpointError: missing, damaged, truncated, bit-flipped or foreign file, a config that
            does not match the tensors, or a newer format version.
    """
    path = Path(path)
    raw, header = _open_checked(path)
    meta = _parse_metadata(path, raw)
    cfg = meta["config"]
    if meta["class"] != "LSML":
        raise CheckpointError(f"{str(path)!r} holds class {meta['class']!r}, expected 'LSML'")
    shapes = _validated_config(path, cfg)
    if set(header) != set(shapes):
        raise CheckpointError(
            f"{str(path)!r} does not match its own config: tensors {sorted(header)}, expected "
            f"{sorted(shapes)}"
        )
    want = _SAFETENSORS_DTYPES[cfg["dtype"]]
    for name, shape in shapes.items():
        got_shape, got_dtype = header[name]
        if got_shape != shape or got_dtype != want:
            raise CheckpointError(
                f"{str(path)!r} does not match its own config: tensor {name!r} is {got_dtype} "
                f"{tuple(got_shape)}, the config says {want} {tuple(shape)}"
            )
    if meta["format_version"] >= 2 and "sha256" not in raw:
        raise CheckpointError(f"{str(path)!r} has no sha256 checksum (required by format 2)")
    try:
        tensors = load_file(str(path))
    except (SafetensorError, OSError, ValueError, RuntimeError) as e:
        raise CheckpointError(f"{str(path)!r} is damaged or truncated: {e}") from e
    if "sha256" in raw:
        digest = _checksum(raw["config"], raw.get("extra", "{}"), tensors)
        if digest != raw["sha256"]:
            raise CheckpointError(
                f"{str(path)!r} fails its sha256 checksum (stored {raw['sha256'][:16]}..., "
                f"computed {digest[:16]}...): the file is damaged"
            )
    for name, t in tensors.items():
        if not bool(torch.isfinite(t).all()):
            raise CheckpointError(f"{str(path)!r} has non-finite values in tensor {name!r}")
    for name in ("scale", "sigma2"):
        v = float(tensors[name])
        if not (math.isfinite(v) and v > 0):
            raise CheckpointError(f"{str(path)!r} has {name} = {v!r}; it must be > 0")
    try:
        model = LSML(
            cfg["ambient_dim"],
            cfg["manifold_dim"],
            cfg["n_centres"],
            cfg["n_anchors"],
            cfg["constant_feature"],
            dtype=FLOAT_DTYPES[cfg["dtype"]],
            n_neighbours=cfg["n_neighbours"],
            cross_neighbours=cfg["cross_neighbours"],
        )
        model.load_state_dict(tensors, strict=True)
    except (TorchManifoldError, TypeError, RuntimeError) as e:
        raise CheckpointError(f"{str(path)!r} does not match its own config: {e}") from e
    return model
