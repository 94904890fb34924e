"""The files the viewer opens: a path from ``mrrt plan -o``, a trajectory from ``mrrt execute
--export``, and a result set (its trial records), read without running anything."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import ViewerError

KINDS = ("plan", "trajectory", "result set")


@dataclass
class Opened:
    """What a file holds for the viewer.

    Attributes:
        kind: "plan", "trajectory" or "result set".
        label: one line naming it.
        path: (T, dim) the planned vertices [rad], or None (a result set before a record is
            chosen).
        trajectory: the exported :class:`robots.sim.TimedTrajectory` (kind "trajectory").
        meta: what the file says about the run: task, planner, seed, target, stance,
            end_support, status, metrics (those it has).
        records: the result set's trial records that hold a path (kind "result set").
    """

    kind: str
    label: str
    path: np.ndarray | None = None
    trajectory: object | None = None
    meta: dict = field(default_factory=dict)
    records: list[dict] = field(default_factory=list)


def record_label(i: int, rec: dict) -> str:
    """One line for a trial record of a result set."""
    bits = [rec.get("task"), rec.get("planner"), f"seed {rec.get('seed')}", rec.get("status")]
    return f"{i}: " + " ".join(str(b) for b in bits if b is not None)


def record_meta(rec: dict) -> dict:
    """The run facts of a trial record (its settings, metrics and goal)."""
    keys = ("task", "planner", "seed", "status", "stop_reason", "path_length", "tree_size",
            "n_invalid", "invalid_reasons", "planning_time_s", "target")  # fmt: skip
    return {k: rec[k] for k in keys if k in rec}


def read(path, planning_joints, joint_names) -> Opened:
    """Read a viewer file.

    Args:
        path: a path JSON (``mrrt plan -o``), an exported trajectory (its CSV or JSON sidecar,
            ``mrrt execute --export``) or a result-set folder (``result_set.json`` inside).
        planning_joints: the robot's planning joints (a path's columns).
        joint_names: the robot's actuated joints (a trajectory's columns).

    Raises:
        ViewerError: the file is missing or none of these, naming it and what was found.
    """
    from ..path_file import FORMAT as PATH_FORMAT
    from ..path_file import PathFileError, parse_path
    from ..sim import load_trajectory
    from ..sim.execution import FORMAT as TRAJ_FORMAT

    p = Path(path).expanduser()
    if p.is_dir():
        return _result_set(p)
    if not p.is_file():
        raise ViewerError(f"{str(p)!r}: no such file or folder")
    doc = None
    if p.suffix.lower() == ".json":
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as e:
            raise ViewerError(f"{str(p)!r}: not a readable JSON file: {e}") from None
    sidecar = p.with_suffix(".json")
    if doc is None and p.suffix.lower() == ".csv" and sidecar.is_file():
        try:
            doc = json.loads(sidecar.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as e:
            raise ViewerError(f"{str(sidecar)!r}: not a readable JSON file: {e}") from None
    fmt = doc.get("format") if isinstance(doc, dict) else None
    if fmt == TRAJ_FORMAT:
        from ..exceptions import RobotError

        try:
            traj = load_trajectory(p)
        except RobotError as e:
            raise ViewerError(str(e)) from None
        if tuple(traj.joint_names) != tuple(joint_names):
            raise ViewerError(f"{str(p)!r}: its joints {traj.joint_names} are not the robot's")
        return Opened("trajectory", f"trajectory {p.name}", traj.path, traj)
    if fmt == PATH_FORMAT:
        try:
            planned = parse_path(doc, str(p), joint_names=planning_joints)
        except PathFileError as e:
            raise ViewerError(str(e)) from None
        keys = ("task", "planner", "seed", "status", "target", "stance", "end_support")
        meta = {k: getattr(planned, k) for k in keys if getattr(planned, k) is not None}
        if doc.get("metrics") is not None:
            meta["metrics"] = planned.metrics
        if meta.get("target") is not None:
            meta["target"] = list(meta["target"])
        return Opened("plan", f"plan {p.name}", planned.vertices, meta=meta)
    raise ViewerError(
        f"{str(p)!r}: format {fmt!r}; the viewer opens a path ({PATH_FORMAT!r}, mrrt plan -o), "
        f"an exported trajectory ({TRAJ_FORMAT!r}, mrrt execute --export) or a result-set folder"
    )


def _result_set(p: Path) -> Opened:
    from ..runner import OutputDirError, RunnerError
    from ..runner.records import read_records
    from ..runner.results import RECORDS, read_result_set

    try:
        read_result_set(p)
        _, jobs, _ = read_records(p / RECORDS)
    except (OutputDirError, RunnerError, OSError) as e:
        raise ViewerError(f"{str(p)!r}: {e}") from None
    recs = [j.record for j in jobs if j.ok and isinstance(j.record, dict) and j.record.get("path")]
    if not recs:
        raise ViewerError(f"{str(p)!r}: the result set holds no trial record with a path")
    return Opened("result set", f"result set {p.name} ({len(recs)} paths)", records=recs)
