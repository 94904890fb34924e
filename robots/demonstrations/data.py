"""The demonstration file format (version 2): reading, validating, writing, importing CSV.

A demonstration file is UTF-8 JSON, written by :func:`save` in one canonical layout (a flat list of
numbers on one line, one space of indent a level, floats in shortest round-trip form), so
that ``save(load_demonstrations(p), p)`` rewrites a saved file byte for byte::

    {
     "format": "manifold-rrt.demonstrations",   # fixed: what the file is
     "format_version": 2,                       # integer; this code reads 1 and 2
     "task": "step",                            # task name (free text, non-empty)
     "joint_names": ["l_hip_roll", ...],        # the column order of every sample (10 names)
     "dt": 0.005,                               # sampling period [s], > 0
     "metadata": {...},                         # provenance, a JSON object (see below)
     "trajectories": [                          # at least one; the original first
      {
       "label": "original",                     # string
       "parameter": null,                       # task parameter of this instance, or null
       "keyframes": [{"time": 0.0, "left": [x, y, z], "right": [x, y, z]}, ...] or null,
       "samples": [[q_1 ... q_10], ...]         # (T, 10) joint angles [rad], T >= 2, finite
      }, ...]
    }

The keyframes of a trajectory are the sole keyframes it was actually played from (for a
perturbed instance: the perturbed ones), so each instance can be rebuilt from its own file with
``record.play``. ``metadata`` of generated files holds the generator settings: ``seed``,
``sigma_m``, ``n_perturbed``, ``max_tries``, ``perturbation``, ``tries``, ``rejected``,
``end_support``, ``paper_length``, ``description``, ``motion``, ``duration_s``, ``keyframes``
(the nominal ones) and ``made_by``. A family file (one trajectory per value of a task parameter)
also has ``metadata["parameter"] = {"name": ..., "unit": ..., ...}`` and a number in every
trajectory's ``parameter``. Version 1 files (one list of (T, 10) lists under ``trajectories``,
only the nominal keyframes in ``metadata``) still load.

Bring your own joint angles with :func:`from_csv`: one CSV file per trajectory (the first is the
original), a header row naming the joints (any order; every planning joint once) and, optionally,
a ``time`` column [s] sampled uniformly::

    time,l_hip_roll,l_hip_pitch,l_knee,l_ankle_pitch,l_ankle_roll,r_hip_roll,...
    0.000,-0.06,0.35,0.7,...

    demos = from_csv(["walk_a.csv", "walk_b.csv"], task="my_walk")   # dt from the time column
    demos = from_csv("angles.csv", dt=0.005, degrees=True)           # no time column
    save(demos, "my_walk.json")
    demos = load_demonstrations("my_walk.json")

Every problem found on load raises :class:`DemonstrationFormatError`, naming the file and the
field (e.g. ``trajectories[1].samples[37]``).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import RobotError
from .names import DATA_DIR, FAMILY_DIR
from .tasks import Keyframe

FORMAT = "manifold-rrt.demonstrations"
FORMAT_VERSION = 2
_TOP_KEYS = ("format", "format_version", "task", "joint_names", "dt", "metadata", "trajectories")
_TRAJ_KEYS = ("label", "parameter", "keyframes", "samples")
_TIME_COLUMNS = ("time", "t", "time_s")


class DemonstrationFormatError(RobotError, ValueError):
    """A demonstration file (or CSV) that cannot be read: damaged, foreign, newer, invalid.

    Attributes:
        path: the file.
        field: the offending field (e.g. ``"trajectories[0].samples[3]"``), or None.
    """

    def __init__(self, path: str | os.PathLike | None, field: str | None, problem: str) -> None:
        self.path = None if path is None else str(path)
        self.field = field
        where = f"{self.path!r}" if path is not None else "demonstrations"
        super().__init__(f"{where}: {problem}" if field is None else f"{where}: {field}: {problem}")


@dataclass
class Demonstrations:
    """The demonstrations of one task: the original first, then the other instances.

    Attributes:
        task: task name.
        joint_names: the robot's planning joints, the column order of every trajectory.
        dt: sampling period [s].
        trajectories: list of (T_i, dim) arrays [rad]; trajectories[0] is the original.
        metadata: provenance: generator settings, tries and rejections, nominal keyframes.
        keyframes: per trajectory, the sole keyframes it was played from, or None (unknown,
            e.g. imported); None altogether when no trajectory has any.
        parameters: per trajectory, the task parameter's value (family files), or None.
        labels: per trajectory, a short name ("original", "perturbed 1", ...), or None for
            the default labels.
    """

    task: str
    joint_names: tuple[str, ...]
    dt: float
    trajectories: list[np.ndarray]
    metadata: dict[str, Any] = field(default_factory=dict)
    keyframes: list[tuple[Keyframe, ...] | None] | None = None
    parameters: list[float] | None = None
    labels: list[str] | None = None

    def __repr__(self) -> str:
        lengths = [len(t) for t in self.trajectories]
        extra = "" if self.parameters is None else f", {self.parameter['name']}={self.parameters}"
        return f"Demonstrations(task={self.task!r}, dt={self.dt}, lengths={lengths}{extra})"

    def motion(self):
        """The nominal keyframes as a `MotionSpec`, rebuilt from the metadata, or None when the
        file does not record them (e.g. imported)."""
        from .tasks import MotionSpec

        m = self.metadata
        if not all(k in m for k in ("keyframes", "duration_s", "end_support")):
            return None
        return MotionSpec(
            name=m.get("motion", self.task),
            keyframes=_keyframes(None, "metadata.keyframes", m["keyframes"]),
            duration=float(m["duration_s"]),
            end_support=m["end_support"],
            paper_length=m.get("paper_length"),
            description=m.get("description", ""),
        )

    @property
    def original(self) -> np.ndarray:
        """(T, dim) the original trajectory."""
        return self.trajectories[0]

    @property
    def start(self) -> np.ndarray:
        """(dim,) the planning problem's start: the original's first point."""
        return self.original[0]

    @property
    def goal(self) -> np.ndarray:
        """(dim,) the planning problem's goal: the original's last point."""
        return self.original[-1]

    @property
    def robot(self) -> str:
        """The registered robot these are of: ``metadata["robot"]``, else the registry's
        default robot (files written before robots were named)."""
        return _file_robot(None, self.metadata)

    @property
    def parameter(self) -> dict[str, Any] | None:
        """The task parameter that a family spans ({"name", "unit", ...}), or None."""
        return self.metadata.get("parameter")

    def trajectory_labels(self) -> list[str]:
        """The label of each trajectory ("original", "perturbed i" unless set)."""
        if self.labels is not None:
            return list(self.labels)
        return ["original"] + [f"perturbed {i}" for i in range(1, len(self.trajectories))]

    def to_json(self) -> dict[str, Any]:
        """The file's content as a JSON-ready dict (format version 2)."""
        n = len(self.trajectories)
        kfs = self.keyframes if self.keyframes is not None else [None] * n
        params = self.parameters if self.parameters is not None else [None] * n
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "task": self.task,
            "joint_names": list(self.joint_names),
            "dt": float(self.dt),
            "metadata": self.metadata,
            "trajectories": [
                {
                    "label": label,
                    "parameter": None if p is None else float(p),
                    "keyframes": None if kf is None else [keyframe_to_json(k) for k in kf],
                    "samples": np.asarray(t, dtype=float).tolist(),
                }
                for label, p, kf, t in zip(
                    self.trajectory_labels(), params, kfs, self.trajectories, strict=True
                )
            ],
        }


def keyframe_to_json(k: Keyframe) -> dict[str, Any]:
    """A keyframe as {"time", "left", "right"} with plain floats."""
    return {
        "time": float(k.time),
        "left": [float(v) for v in k.left],
        "right": [float(v) for v in k.right],
    }


# ------------------------------------------------------------------------------------ writing


def _encode(x: Any, indent: int = 0) -> str:
    """Canonical JSON: objects and nested lists one item a line, flat lists on one line."""
    pad = " " * (indent + 1)
    if isinstance(x, dict):
        if not x:
            return "{}"
        items = [f"{pad}{json.dumps(str(k))}: {_encode(v, indent + 1)}" for k, v in x.items()]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    if isinstance(x, (list, tuple)):
        if not x:
            return "[]"
        if all(v is None or isinstance(v, (bool, int, float, str)) for v in x):
            return "[" + ", ".join(_encode(v) for v in x) + "]"
        items = [pad + _encode(v, indent + 1) for v in x]
        return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"
    if isinstance(x, np.generic):
        x = x.item()
    return json.dumps(x, allow_nan=False)


def dumps(demos: Demonstrations, joint_names: Sequence[str] | None = None) -> str:
    """The canonical text of a demonstration file (validated first; ``joint_names``: the
    expected column order, default the planning joints of the robot the metadata names)."""
    doc = demos.to_json()
    _validate(doc, None, joint_names)
    try:
        return _encode(doc) + "\n"
    except (TypeError, ValueError) as e:  # non-JSON or non-finite metadata
        raise DemonstrationFormatError(None, "metadata", f"not JSON-serialisable: {e}") from e


def save(
    demos: Demonstrations, path: str | os.PathLike, joint_names: Sequence[str] | None = None
) -> Path:
    """Write a demonstration file atomically, in the canonical layout of format version 2.

    Floats are written in shortest round-trip form, so reloading is exact and a loaded file
    saves to the same bytes.

    Args:
        demos: the demonstrations.
        path: the file.
        joint_names: the expected column order; default the planning joints of the robot
            ``metadata["robot"]`` names (the registry's default robot where it names none).

    Raises:
        DemonstrationFormatError: the demonstrations would not make a valid file.
    """
    path = Path(path)
    text = dumps(demos, joint_names)
    from torchmanifold.io import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


# ------------------------------------------------------------------------------------ reading


def robot_joints(robot: str | None = None) -> tuple[str, ...]:
    """The planning joints of a registered robot (None: the registry's default robot), the
    column order its demonstration files must have."""
    from ..registry import driver

    return tuple(driver(robot).planning_joints)


def _file_robot(path, meta: Any) -> str:
    """The robot a file's metadata names (``metadata.robot``), else the registry's default."""
    from ..registry import registry

    reg = registry()
    robot = meta.get("robot") if isinstance(meta, dict) else None
    if robot is None:
        return reg.default
    if robot not in reg.names:
        _fail(path, "metadata.robot", f"unknown robot {robot!r}; registered: {list(reg.names)}")
    return robot


def _fail(path, fld, problem):
    raise DemonstrationFormatError(path, fld, problem)


def _finite_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _samples(path, fld: str, rows: Any, width: int) -> np.ndarray:
    if not isinstance(rows, list) or len(rows) < 2:
        _fail(path, fld, "expected a list of at least 2 samples (rows)")
    for i, row in enumerate(rows):
        if not isinstance(row, list):
            _fail(path, f"{fld}[{i}]", f"expected a list of {width} numbers; got {row!r:.40}")
        if len(row) != width:
            _fail(path, f"{fld}[{i}]", f"row has {len(row)} values, expected {width} (one a joint)")
        for j, v in enumerate(row):
            if not _finite_number(v):
                _fail(path, f"{fld}[{i}][{j}]", f"expected a finite number [rad]; got {v!r}")
    return np.array(rows, dtype=float)


def _keyframes(path, fld: str, raw: Any) -> tuple[Keyframe, ...] | None:
    if raw is None:
        return None
    if not isinstance(raw, list) or not raw:
        _fail(path, fld, "expected a non-empty list of keyframes or null")
    out, last = [], -math.inf
    for k, kf in enumerate(raw):
        f = f"{fld}[{k}]"
        if not isinstance(kf, dict) or sorted(kf) != ["left", "right", "time"]:
            _fail(path, f, 'expected {"time": s, "left": [x, y, z], "right": [x, y, z]}')
        if not _finite_number(kf["time"]) or kf["time"] <= last:
            _fail(path, f"{f}.time", f"expected increasing finite times [s]; got {kf['time']!r}")
        last = kf["time"]
        for side in ("left", "right"):
            v = kf[side]
            if not isinstance(v, list) or len(v) != 3 or not all(map(_finite_number, v)):
                _fail(path, f"{f}.{side}", f"expected 3 finite offsets [m]; got {v!r}")
        out.append(
            Keyframe(
                float(kf["time"]),
                tuple(float(v) for v in kf["left"]),
                tuple(float(v) for v in kf["right"]),
            )
        )
    return tuple(out)


def _validate(raw: Any, path, joint_names: Sequence[str] | None) -> Demonstrations:
    """Check a parsed file field by field and build the demonstrations."""
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        got = raw.get("format") if isinstance(raw, dict) else type(raw).__name__
        _fail(path, "format", f"not a demonstrations file (expected {FORMAT!r}; got {got!r})")
    version = raw.get("format_version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        _fail(path, "format_version", f"expected an integer >= 1; got {version!r}")
    if version > FORMAT_VERSION:
        _fail(
            path,
            "format_version",
            f"version {version} is newer than this code reads ({FORMAT_VERSION}); upgrade",
        )
    for key in _TOP_KEYS:
        if key not in raw:
            _fail(path, key, "missing")
    extra = sorted(set(raw) - set(_TOP_KEYS))
    if extra:
        _fail(path, extra[0], f"unknown field; a version {version} file has {list(_TOP_KEYS)}")
    task = raw["task"]
    if not isinstance(task, str) or not task:
        _fail(path, "task", f"expected a non-empty string; got {task!r}")
    names = raw["joint_names"]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        _fail(path, "joint_names", f"expected a list of joint names; got {names!r:.60}")
    robot = _file_robot(path, raw["metadata"])
    expected = tuple(joint_names) if joint_names is not None else robot_joints(robot)
    if tuple(names) != expected:
        missing = [n for n in expected if n not in names]
        unknown = [n for n in names if n not in expected]
        detail = f"missing {missing}, unknown {unknown}" if missing or unknown else "wrong order"
        _fail(path, "joint_names", f"expected {list(expected)} in this order ({detail})")
    dt = raw["dt"]
    if not _finite_number(dt) or dt <= 0:
        _fail(path, "dt", f"expected a sampling period > 0 [s]; got {dt!r}")
    meta = raw["metadata"]
    if not isinstance(meta, dict):
        _fail(path, "metadata", f"expected a JSON object; got {type(meta).__name__}")
    param = meta.get("parameter")
    if param is not None and (
        not isinstance(param, dict)
        or not isinstance(param.get("name"), str)
        or not isinstance(param.get("unit"), str)
    ):
        _fail(path, "metadata.parameter", 'expected {"name": str, "unit": str, ...}')
    trajs = raw["trajectories"]
    if not isinstance(trajs, list) or not trajs:
        _fail(path, "trajectories", "expected a non-empty list (the original first)")
    width = len(names)
    samples, labels, kfs, params = [], [], [], []
    for i, t in enumerate(trajs):
        fld = f"trajectories[{i}]"
        if version == 1:  # a bare (T, 10) list; the nominal keyframes belong to the original
            samples.append(_samples(path, fld, t, width))
            labels.append("original" if i == 0 else f"perturbed {i}")
            nominal = meta.get("keyframes") if i == 0 else None
            kfs.append(_keyframes(path, "metadata.keyframes", nominal))
            params.append(None)
            continue
        if not isinstance(t, dict) or "samples" not in t:
            _fail(path, fld, 'expected an object with "samples"')
        unknown = sorted(set(t) - set(_TRAJ_KEYS))
        if unknown:
            _fail(path, f"{fld}.{unknown[0]}", f"unknown field; allowed {list(_TRAJ_KEYS)}")
        samples.append(_samples(path, f"{fld}.samples", t["samples"], width))
        label = t.get("label", "original" if i == 0 else f"perturbed {i}")
        if not isinstance(label, str):
            _fail(path, f"{fld}.label", f"expected a string; got {label!r}")
        labels.append(label)
        kfs.append(_keyframes(path, f"{fld}.keyframes", t.get("keyframes")))
        p = t.get("parameter")
        if p is not None and not _finite_number(p):
            _fail(path, f"{fld}.parameter", f"expected a finite number or null; got {p!r}")
        params.append(None if p is None else float(p))
    if param is not None and any(p is None for p in params):
        i = params.index(None)
        _fail(path, f"trajectories[{i}].parameter", f"a family file needs a {param['name']} value")
    if param is None and any(p is not None for p in params):
        _fail(path, "metadata.parameter", "trajectories carry parameter values but no parameter")
    return Demonstrations(
        task,
        tuple(names),
        float(dt),
        samples,
        meta,
        keyframes=None if all(k is None for k in kfs) else kfs,
        parameters=None if param is None else params,
        labels=labels,
    )


def read(path: str | os.PathLike, joint_names: Sequence[str] | None = None) -> Demonstrations:
    """Read and validate a demonstration file (format version 1 or 2).

    Args:
        path: the file.
        joint_names: the expected column order; default the planning joints of the robot the
            file's ``metadata.robot`` names (the registry's default robot where none).

    Raises:
        DemonstrationFormatError: missing, unreadable, truncated, foreign, newer or invalid.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise DemonstrationFormatError(path, None, f"cannot read demonstrations: {e}") from e
    try:
        raw = json.loads(text)
    except ValueError as e:
        problem = f"cannot read demonstrations: not valid JSON (damaged or truncated?): {e}"
        raise DemonstrationFormatError(path, None, problem) from e
    return _validate(raw, path, joint_names)


def load_demonstrations(
    source: str | os.PathLike, joint_names: Sequence[str] | None = None
) -> Demonstrations:
    """Demonstrations from a file path, or from a shipped set's name ("step", any registered
    robot's: "carry") as a shortcut.

    A plain name without a folder or suffix that names a shipped set loads the shipped file;
    anything else is a path.

    Raises:
        DemonstrationFormatError: the file is missing or invalid (the message names the file and
            the field).
    """
    s = os.fspath(source)
    if isinstance(s, str) and os.sep not in s and "/" not in s and not s.endswith(".json"):
        if (DATA_DIR / f"{s}.json").is_file():
            return read(DATA_DIR / f"{s}.json", joint_names)
        from ..registry import registry

        reg = registry()
        found = reg.shipped_task(s)
        if found is not None:
            return read(found[1], joint_names)
        if not Path(s).exists():
            shipped = sorted(reg.shipped_tasks())
            raise DemonstrationFormatError(
                s, None, f"no such file, nor a shipped set; shipped: {shipped}"
            )
    return read(s, joint_names)


def load(task: str, directory: str | os.PathLike | None = None) -> Demonstrations:
    """The shipped demonstrations of a task by name ("step", "kick", "backstep", "walk"), or
    ``directory/<task>.json``."""
    folder = Path(directory) if directory is not None else DATA_DIR
    path = folder / f"{task}.json"
    if not path.is_file():
        known = sorted(p.stem for p in folder.glob("*.json"))
        raise RobotError(f"unknown task {task!r}; choose one of {known}")
    return read(path)


def load_family(source: str | os.PathLike) -> Demonstrations:
    """A demonstration family: one trajectory per value of a task parameter.

    Args:
        source: a family's name ("step", "kick", "backstep": the shipped files in
            ``robots/data/demonstrations/families/``) or a file path.

    Returns:
        Demonstrations whose ``parameters`` holds each trajectory's value and ``parameter``
        the parameter's name and unit.

    Raises:
        DemonstrationFormatError: no such family, or the file has no parameter values.
    """
    s = os.fspath(source)
    path = FAMILY_DIR / f"{s}.json" if (FAMILY_DIR / f"{s}.json").is_file() else Path(s)
    if not path.is_file():
        known = sorted(p.stem for p in FAMILY_DIR.glob("*.json"))
        raise DemonstrationFormatError(s, None, f"no such file, nor a shipped family; {known}")
    demos = read(path)
    if demos.parameters is None:
        raise DemonstrationFormatError(path, "metadata.parameter", "not a family file")
    return demos


# ---------------------------------------------------------------------------------- CSV import


def _read_csv(path: Path, dt: float | None, names: tuple[str, ...], degrees: bool):
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:  # spreadsheets write a BOM
            rows = [r for r in csv.reader(f) if r and any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise DemonstrationFormatError(path, None, f"cannot read CSV: {e}") from e
    if len(rows) < 3:
        _fail(path, "rows", "expected a header row and at least 2 samples")
    header = [c.strip() for c in rows[0]]
    time_cols = [i for i, c in enumerate(header) if c.lower() in _TIME_COLUMNS]
    if len(time_cols) > 1:
        _fail(path, "header", f"more than one time column: {[header[i] for i in time_cols]}")
    joints = [c for i, c in enumerate(header) if i not in time_cols]
    unknown = [c for c in joints if c not in names]
    missing = [n for n in names if n not in joints]
    dup = sorted({c for c in joints if joints.count(c) > 1})
    if unknown or missing or dup:
        _fail(
            path,
            "header",
            f"columns must be the joints {list(names)} (any order) and optionally one of "
            f"{list(_TIME_COLUMNS)}; unknown {unknown}, missing {missing}, repeated {dup}",
        )
    values = np.empty((len(rows) - 1, len(header)))
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            _fail(path, f"line {r}", f"has {len(row)} values, the header {len(header)}")
        for c, cell in enumerate(row):
            try:
                v = float(cell)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                _fail(path, f"line {r}, column {header[c]!r}", f"not a finite number: {cell!r}")
            values[r - 2, c] = v
    order = [header.index(n) for n in names]
    q = values[:, order]
    if degrees:
        q = np.deg2rad(q)
    if time_cols:
        t = values[:, time_cols[0]]
        steps = np.diff(t)
        period = float(steps.mean())
        if period <= 0 or np.abs(steps - period).max() > 1e-6 * max(1.0, abs(period)) + 1e-9:
            _fail(
                path,
                f"column {header[time_cols[0]]!r}",
                "time must increase in equal steps; resample the motion before importing",
            )
        if dt is not None and abs(period - dt) > 1e-6 * dt:
            _fail(path, f"column {header[time_cols[0]]!r}", f"period {period} s but dt={dt}")
        dt = dt if dt is not None else period
    elif dt is None:
        _fail(path, "dt", "no time column: pass dt= (the sampling period [s])")
    return q, dt


def from_csv(
    paths: str | os.PathLike | Sequence[str | os.PathLike],
    dt: float | None = None,
    *,
    task: str = "imported",
    joint_names: Sequence[str] | None = None,
    degrees: bool = False,
    description: str = "",
    robot: str | None = None,
) -> Demonstrations:
    """Import joint-angle trajectories from CSV files: one file per trajectory, the original
    first.

    Args:
        paths: one CSV file or several.
        dt: sampling period [s]; optional when the files have a ``time`` column (``t`` and
            ``time_s`` also work), which must then advance in equal steps of dt.
        task: task name written into the demonstrations.
        joint_names: the planning joints; default ``robot``'s. The header names each of them
            once, in any order; columns are reordered into this order.
        degrees: the angles are in degrees (default radians).
        description: free text kept in the metadata.
        robot: the registered robot the angles are of (kept in the metadata); None: the
            registry's default robot.

    Returns:
        Demonstrations (metadata records the imported files); save them with :func:`save`.

    Raises:
        DemonstrationFormatError: naming the file and the line or column at fault.
    """
    files = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    if not files:
        raise DemonstrationFormatError(None, "paths", "no CSV file given")
    if dt is not None and (not _finite_number(dt) or dt <= 0):
        raise DemonstrationFormatError(None, "dt", f"expected a period > 0 [s]; got {dt!r}")
    names = tuple(joint_names) if joint_names is not None else robot_joints(robot)
    trajs, period = [], dt
    for p in files:
        q, period_i = _read_csv(Path(p), dt, names, degrees)
        if period is not None and abs(period_i - period) > 1e-6 * period:
            _fail(p, "time", f"period {period_i} s differs from the first file's {period} s")
        period = period if period is not None else period_i
        trajs.append(q)
    meta = {
        "description": description,
        "imported_from": [Path(p).name for p in files],
        "degrees": degrees,
        "made_by": "robots.demonstrations.from_csv",
    }
    if robot is not None:
        meta = {"robot": robot, **meta}
    return Demonstrations(task, names, float(period), trajs, meta)
