"""The demonstration file format: JSON with the trajectories and how they were made."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from torchmanifold.io import atomic_path

from ..exceptions import RobotError

FORMAT = "manifold-rrt.demonstrations"
FORMAT_VERSION = 1
DATA_DIR = Path(__file__).parents[1] / "data" / "demonstrations"


@dataclass
class Demonstrations:
    """The demonstrations of one task: the original first, then its perturbed instances.

    Attributes:
        task: task name.
        joint_names: the 10 planning joints, the column order of every trajectory.
        dt: sampling period [s].
        trajectories: list of (T_i, 10) arrays [rad]; trajectories[0] is the original.
        metadata: seed, perturbation size, tries and rejections, keyframes, generator.
    """

    task: str
    joint_names: tuple[str, ...]
    dt: float
    trajectories: list[np.ndarray]
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def original(self) -> np.ndarray:
        """(T, 10) the hand-crafted trajectory."""
        return self.trajectories[0]

    @property
    def start(self) -> np.ndarray:
        """(10,) the planning problem's start: the original's first point."""
        return self.original[0]

    @property
    def goal(self) -> np.ndarray:
        """(10,) the planning problem's goal: the original's last point."""
        return self.original[-1]

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "task": self.task,
            "joint_names": list(self.joint_names),
            "dt": self.dt,
            "metadata": self.metadata,
            "trajectories": [t.tolist() for t in self.trajectories],
        }


def save(demos: Demonstrations, path: str | os.PathLike) -> Path:
    """Write atomically as JSON (floats in shortest round-trip form, so reloading is exact)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(demos.to_json(), indent=1) + "\n")
    return path


def read(path: str | os.PathLike) -> Demonstrations:
    """Read a demonstrations file, checking its format.

    Raises:
        RobotError: missing, unreadable, foreign or newer file.
    """
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise RobotError(f"cannot read demonstrations {str(path)!r}: {e}") from e
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise RobotError(f"{str(path)!r} is not a demonstrations file (format {FORMAT!r})")
    if int(raw.get("format_version", 0)) > FORMAT_VERSION:
        raise RobotError(
            f"{str(path)!r} has format_version {raw['format_version']}, newer than {FORMAT_VERSION}"
        )
    trajs = [np.asarray(t, dtype=float) for t in raw["trajectories"]]
    for i, t in enumerate(trajs):
        if t.ndim != 2 or t.shape[1] != len(raw["joint_names"]) or not np.isfinite(t).all():
            raise RobotError(
                f"{str(path)!r}: trajectory {i} has shape {t.shape} or non-finite values"
            )
    return Demonstrations(
        raw["task"], tuple(raw["joint_names"]), float(raw["dt"]), trajs, raw["metadata"]
    )


def load(task: str, directory: str | os.PathLike | None = None) -> Demonstrations:
    """The shipped demonstrations of a task ("step", "kick" or "backstep")."""
    from .tasks import TASKS

    if task not in TASKS:
        raise RobotError(f"unknown task {task!r}; choose one of {sorted(TASKS)}")
    return read(Path(directory or DATA_DIR) / f"{task}.json")
