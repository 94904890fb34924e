"""Planned-path files: the joint-space path that ``mrrt plan`` writes and ``mrrt execute``, the
viewer and any Python code read (:func:`read_path`). Nothing here names a robot: a reader given
the robot's joint names checks the file's columns against them.

JSON (UTF-8), format version 1::

    {"format": "manifold-rrt.path", "format_version": 1,
     "joint_names": [D names],                       # the path's columns, unique
     "path": [[q_1 ... q_D], ...],                   # (T, D) finite vertices [rad], T >= 1
     # the rest is optional (a hand-made path may leave it out) and null where unknown:
     "planner": "mRRT", "seed": 0, "success": true, "status": "success", "end": "connected",
     "task": str, "demonstrations": str, "model": str,
     "start": [D numbers] [rad], "goal": [D numbers] [rad], "target": [x, y, z] [m],
     "stance": "r", "end_support": "double",
     "metrics": {"path_length": ..., "n_samples": ..., ...}}  # name -> number or null

A key outside this list, a value of another type or a newer ``format_version`` is an error that
names the file, the key and the value (:class:`PathFileError`).

CSV (``mrrt plan --csv``): a header row of the D joint names, then one row per vertex [rad]
(:func:`write_path_csv`, :func:`read_path_csv`).
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .exceptions import RobotError

FORMAT = "manifold-rrt.path"
FORMAT_VERSION = 1
_TEXT_KEYS = ("planner", "status", "end", "task", "demonstrations", "model", "stance",
              "end_support")  # fmt: skip
_KEYS = (
    "format", "format_version", "joint_names", "planner", "seed", "success", "status", "end",
    "task", "demonstrations", "model", "start", "goal", "target", "stance", "end_support",
    "metrics", "path",
)  # fmt: skip
"""Every key of a version-1 file, in the order they are written."""


class PathFileError(RobotError, ValueError):
    """A path file that cannot be read: missing, not JSON/CSV, another format or a bad value."""


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """A planned joint-space path and what the planning run says about it.

    Attributes:
        joint_names: (D,) the columns of ``vertices``.
        vertices: (T, D) float64 joint angles [rad], T >= 1, from start to end.
        planner, seed, success, status, end: the planning run (None: not recorded).
        task, demonstrations, model: the task's name, the demonstration file and the manifold
            checkpoint the run used (None: not recorded).
        start, goal: (D,) the configurations asked for [rad], or None.
        target: (3,) the swing-sole target relative to the stance sole [m], or None.
        stance, end_support: the stance foot and the support phase asked at the goal, or None.
        metrics: the run's metrics by name (path_length, n_samples, ...).
    """

    joint_names: tuple[str, ...]
    vertices: np.ndarray
    planner: str | None = None
    seed: int | None = None
    success: bool | None = None
    status: str | None = None
    end: str | None = None
    task: str | None = None
    demonstrations: str | None = None
    model: str | None = None
    start: tuple[float, ...] | None = None
    goal: tuple[float, ...] | None = None
    target: tuple[float, ...] | None = None
    stance: str | None = None
    end_support: str | None = None
    metrics: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        doc = self.to_json()
        checked = parse_path(doc, source="PlannedPath")  # one set of rules for files and objects
        for k in ("joint_names", "vertices", "start", "goal", "target", "metrics"):
            object.__setattr__(self, k, getattr(checked, k))

    def to_json(self) -> dict:
        """The file's JSON object (key order as written)."""

        def vec(v):
            return None if v is None else [float(x) for x in v]

        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "joint_names": list(self.joint_names),
            "planner": self.planner,
            "seed": self.seed,
            "success": self.success,
            "status": self.status,
            "end": self.end,
            "task": self.task,
            "demonstrations": self.demonstrations,
            "model": self.model,
            "start": vec(self.start),
            "goal": vec(self.goal),
            "target": vec(self.target),
            "stance": self.stance,
            "end_support": self.end_support,
            "metrics": dict(self.metrics),
            "path": np.asarray(self.vertices, dtype=float).tolist(),
        }


def write_path(file: str | os.PathLike, planned: PlannedPath) -> Path:
    """Write ``planned`` to ``file`` as JSON, atomically (a failure leaves any earlier file as
    it was). Returns the path written."""
    from torchmanifold.io import atomic_path

    file = Path(file)
    text = json.dumps(planned.to_json(), indent=1)
    with atomic_path(file) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return file


def read_path(file: str | os.PathLike, joint_names=None) -> PlannedPath:
    """Read a path file written by :func:`write_path` (``mrrt plan -o``) or by hand.

    Args:
        file: the JSON file.
        joint_names: (D,) the columns the caller needs (a robot's planning joints), or None
            to take the file's.

    Raises:
        PathFileError: unreadable, not this format, a newer version, or a bad value (named).
    """
    p = Path(file)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise PathFileError(f"{str(p)!r}: not a readable JSON file: {e}") from None
    return parse_path(doc, source=str(p), joint_names=joint_names)


def parse_path(doc, source: str = "<path>", joint_names=None) -> PlannedPath:
    """The :class:`PlannedPath` of a path file's JSON object ``doc``; ``source`` names it in
    errors. Strict: every rule of the format in this module's docstring is checked."""
    where = repr(source)
    if not isinstance(doc, dict):
        raise PathFileError(f"{where}: a path file is a JSON object; got {type(doc).__name__}")
    if doc.get("format") != FORMAT:
        raise PathFileError(f"{where}: format {doc.get('format')!r}; expected {FORMAT!r}")
    version = doc.get("format_version")
    if not _is_int(version):
        raise PathFileError(f"{where}: format_version must be an integer; got {version!r}")
    if version != FORMAT_VERSION:
        newer = " (written by a newer manifold-rrt?)" if version > FORMAT_VERSION else ""
        raise PathFileError(
            f"{where}: format_version {version}; this code reads {FORMAT_VERSION}{newer}"
        )
    unknown = sorted(set(doc) - set(_KEYS))
    if unknown:
        raise PathFileError(f"{where}: unknown keys {unknown}; a path file has {list(_KEYS)}")
    for k in ("joint_names", "path"):
        if k not in doc:
            raise PathFileError(f"{where}: no {k!r}")
    names = doc["joint_names"]
    if (
        not isinstance(names, list)
        or not names
        or not all(isinstance(n, str) and n for n in names)
        or len(set(names)) != len(names)
    ):
        raise PathFileError(f"{where}: joint_names must be unique non-empty names; got {names!r}")
    if joint_names is not None and names != list(joint_names):
        raise PathFileError(
            f"{where}: joint_names {names} differ from the expected {list(joint_names)}"
        )
    d = len(names)
    q = _matrix(doc["path"], d, f"{where}: path")
    kw: dict = {}
    for k in _TEXT_KEYS:
        v = doc.get(k)
        if v is not None and not isinstance(v, str):
            raise PathFileError(f"{where}: {k} must be a string or null; got {v!r}")
        kw[k] = v
    seed, success = doc.get("seed"), doc.get("success")
    if seed is not None and not _is_int(seed):
        raise PathFileError(f"{where}: seed must be an integer or null; got {seed!r}")
    if success is not None and not isinstance(success, bool):
        raise PathFileError(f"{where}: success must be true, false or null; got {success!r}")
    for k, n in (("start", d), ("goal", d), ("target", 3)):
        v = doc.get(k)
        kw[k] = None if v is None else tuple(_matrix([v], n, f"{where}: {k}")[0].tolist())
    metrics = doc.get("metrics")
    metrics = {} if metrics is None else metrics
    if not isinstance(metrics, dict):
        raise PathFileError(f"{where}: metrics must be an object; got {metrics!r}")
    for k, v in metrics.items():
        if v is not None and not _is_number(v):
            raise PathFileError(f"{where}: metrics[{k!r}] = {v!r} is not a number")
    return _build(tuple(names), q, seed, success, dict(metrics), kw)


def _build(names, q, seed, success, metrics, kw) -> PlannedPath:
    """A PlannedPath from checked values (no second check)."""
    obj = object.__new__(PlannedPath)
    values = dict(joint_names=names, vertices=q, seed=seed, success=success, metrics=metrics, **kw)
    for k, v in values.items():
        object.__setattr__(obj, k, v)
    return obj


def write_path_csv(file: str | os.PathLike, joint_names, vertices) -> Path:
    """Write (T, D) ``vertices`` [rad] under a header of the D ``joint_names``, atomically, each
    value to 17 significant digits (it reads back exactly). Returns the path written."""
    from torchmanifold.io import atomic_path

    file = Path(file)
    with atomic_path(file) as tmp, tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(joint_names))
        for row in vertices:
            w.writerow([f"{v:.17g}" for v in row])
    return file


def read_path_csv(file: str | os.PathLike, joint_names) -> np.ndarray:
    """(T, D) vertices [rad] of a path CSV whose header is the D ``joint_names`` (a
    spreadsheet's byte-order mark and blank lines are accepted).

    Raises:
        PathFileError: unreadable, another header, or a cell that is not a finite number.
    """
    p = Path(file)
    names = list(joint_names)
    try:
        with p.open(newline="", encoding="utf-8-sig") as f:
            rows = [r for r in csv.reader(f) if r]
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise PathFileError(f"{str(p)!r}: cannot read CSV: {e}") from None
    if not rows or [c.strip() for c in rows[0]] != names:
        raise PathFileError(f"{str(p)!r}: a path CSV needs the header {','.join(names)}")
    out = np.empty((len(rows) - 1, len(names)))
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(names):
            raise PathFileError(f"{str(p)!r}: line {i} has {len(r)} values, not {len(names)}")
        for j, c in enumerate(r):
            try:
                out[i - 2, j] = v = float(c)
            except ValueError:
                raise PathFileError(
                    f"{str(p)!r}: line {i}, {names[j]}: {c!r} is not a number"
                ) from None
            if not math.isfinite(v):
                raise PathFileError(f"{str(p)!r}: line {i}, {names[j]}: {c!r} is not finite")
    return out


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _matrix(rows, d: int, what: str) -> np.ndarray:
    """(T, d) float64 of JSON rows, T >= 1, every entry a finite number (else an error naming
    the first bad entry)."""
    if not isinstance(rows, list | tuple | np.ndarray) or len(rows) == 0:
        raise PathFileError(f"{what} must be a non-empty list of rows of {d} numbers")
    for i, r in enumerate(rows):
        if not isinstance(r, list | tuple | np.ndarray) or len(r) != d:
            raise PathFileError(f"{what}[{i}] must be {d} numbers; got {_short(r)}")
        for j, v in enumerate(r):
            if not _is_number(v) or not math.isfinite(v):
                raise PathFileError(f"{what}[{i}][{j}] = {v!r} is not a finite number")
    return np.array(rows, dtype=np.float64).reshape(len(rows), d)


def _short(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."
