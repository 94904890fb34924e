"""The robot registry: a robot is data. Each robot's package provides a :class:`RobotDriver`
(its scene, planning joints, task frame, default evaluator, execution and shipped tasks); the
registry file ``robots/data/robots.toml`` names them and the default robot (that of a
demonstration file which names none). Everything above ``robots.sim`` (the trial core, the
experiments, the CLI, the demonstrations, the task-space goals) asks the registry for the
robot a task names and works from that robot's ``dim`` and task frame.

Reading the registry loads neither NumPy nor MuJoCo: a driver module imports its robot only
when :meth:`RobotDriver.load` (or another method that needs the model) is called.

A third robot touches its own package (a driver module), one entry in ``robots.toml``, and its
demonstration files (``"robot": "<name>"`` in their metadata).
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import tomllib

from .exceptions import RobotError

REGISTRY_FILE = Path(__file__).resolve().parent / "data" / "robots.toml"
"""The shipped registry: ``default = "<name>"`` and ``[robots.<name>] driver = "module:attr"``."""


@runtime_checkable
class RobotDriver(Protocol):
    """What the experiments need of a robot. Attributes are plain data; methods take the loaded
    robot (:meth:`load`) so that a worker process loads it once.

    Attributes:
        name: the registry name.
        description: one line for reports (what the robot is, what is planned).
        planning_joints: the planned joints, in planning (= demonstration column) order.
        fixed_base: True for a robot bolted down (no feet, no IMU, no balance).
        task_frame: what a task-space target is the position of (for reports and --help).
        tasks: the shipped tasks Table 1 plans by default.
        demonstrations_dir: the folder of the shipped ``<task>.json`` files.
        execution_note: how its paths are executed and the end error measured (a sentence
            for reports).
    """

    name: str
    description: str
    planning_joints: tuple[str, ...]
    fixed_base: bool
    task_frame: str
    tasks: tuple[str, ...]
    demonstrations_dir: Path
    execution_note: str

    def load(self) -> Any:
        """The robot model handle (``dim``, ``planning_joints``, ``planning_lower/upper``,
        ``check``)."""

    def lsml(self, task: str) -> Any:
        """The default :class:`torchmanifold.LSMLConfig` of a task of this robot."""

    def evaluator(self, robot: Any, task: str, rollout: Mapping | None) -> Any:
        """The task's default evaluator (the planners' contract); ``rollout``: settings as a
        dict (the robot's evaluator config fields), None = defaults."""

    def task_point(self, robot: Any, q: Sequence[float], stance: str | None) -> Any:
        """(3,) the task frame's position at configuration q (dim,) [m]."""

    def solve_target(self, robot: Any, task: str, target: Sequence[float], near: Any) -> Any:
        """(dim,) a configuration whose task frame is at ``target`` (3,) [m], from the
        configurations ``near`` (N, dim) (e.g. the demonstrations)."""

    def execute(self, robot: Any, evaluator: Any, path: Any, execution: Any, *, task: str,
                stance: str | None, end_support: str | None, target: Any) -> dict:  # fmt: skip
        """Execute a path (T, dim) as one continuous servo motion judged in physics; the
        record fields ``executable``, ``exec_reason``, ``exec_failed_segment``,
        ``task_error_mm``, ``end_support`` (and any robot-specific ones)."""

    def measure(self, robot: Any, task: str, path: Any) -> dict | None:
        """The task's known-constraint violation along a path (T, dim):
        {quantity: {"max", "mean"}}, or None for a task without a known constraint."""

    def demonstrations_measure(self, robot: Any, task: str, trajectories: Any) -> dict | None:
        """The same measure over every demonstrated sample ((T_i, dim) arrays), or None."""

    def analytic_constraint(self, robot: Any, task: str) -> Any:
        """The task's known constraint as a :class:`planners.ompl.AnalyticConstraint` (for
        planners that plan on the true constraint), or None where the robot has none for it."""

    def generate_demonstrations(self, out: Path, seed: int, only: Sequence[str] | None,
                                families: bool, check: bool) -> int:  # fmt: skip
        """Record the shipped demonstrations again into ``out`` (``check``: compare only);
        the number of files that failed or differ."""

    def report_notes(self, cfg: Any) -> list[str]:
        """Lines for a Table 1 report's "how this run differs" section."""


@dataclass(frozen=True)
class RobotRegistry:
    """Robot names -> driver references ("module:attribute"), and the default robot.

    Attributes:
        drivers: {name: "module:attribute"}.
        default: the robot of a demonstration file that names none.
    """

    drivers: Mapping[str, str]
    default: str

    def __post_init__(self) -> None:
        if self.default not in self.drivers:
            raise RobotError(
                f"the default robot {self.default!r} is not registered ({sorted(self.drivers)})"
            )

    @classmethod
    def from_file(cls, path: str | os.PathLike = REGISTRY_FILE) -> RobotRegistry:
        """Read a registry file (TOML: ``default`` and ``[robots.<name>] driver``).

        Raises:
            RobotError: an unreadable file or a malformed entry, naming it.
        """
        try:
            raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise RobotError(f"robot registry {os.fspath(path)!r}: {e}") from None
        robots = raw.get("robots")
        if not isinstance(robots, dict) or not robots:
            raise RobotError(f"robot registry {os.fspath(path)!r}: no [robots.<name>] entries")
        drivers = {}
        for name, entry in robots.items():
            ref = entry.get("driver") if isinstance(entry, dict) else None
            if not isinstance(ref, str) or ":" not in ref:
                raise RobotError(
                    f"robot registry {os.fspath(path)!r}: robots.{name}.driver must be "
                    f'"module:attribute"; got {ref!r}'
                )
            drivers[name] = ref
        default = raw.get("default")
        if not isinstance(default, str):
            raise RobotError(f"robot registry {os.fspath(path)!r}: default must name a robot")
        return cls(drivers, default)

    @property
    def names(self) -> tuple[str, ...]:
        """The registered robots, in registry order."""
        return tuple(self.drivers)

    def driver(self, name: str | None = None) -> RobotDriver:
        """The driver of robot ``name`` (None: the default robot).

        Raises:
            RobotError: an unknown robot, or a driver that does not import.
        """
        name = self.default if name is None else name
        if name not in self.drivers:
            raise RobotError(f"unknown robot {name!r}; registered: {sorted(self.drivers)}")
        module, attr = self.drivers[name].split(":", 1)
        try:
            drv = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise RobotError(f"robot {name!r}: driver {self.drivers[name]!r}: {e}") from None
        if getattr(drv, "name", None) != name:
            raise RobotError(f"robot {name!r}: its driver is named {getattr(drv, 'name', None)!r}")
        return drv

    def shipped_task(self, task: str) -> tuple[str, Path] | None:
        """(robot name, file) of a shipped task name, or None when no robot ships it."""
        for name in self.drivers:
            drv = self.driver(name)
            path = Path(drv.demonstrations_dir) / f"{task}.json"
            if path.is_file():
                return name, path
        return None

    def robot_for_joints(self, joint_names) -> str | None:
        """The robot whose planning joints are ``joint_names`` (in order), or None."""
        names = tuple(joint_names)
        for name in self.drivers:
            if tuple(self.driver(name).planning_joints) == names:
                return name
        return None

    def shipped_tasks(self) -> dict[str, str]:
        """{task name: robot name} of every shipped demonstration file."""
        out = {}
        for name in self.drivers:
            for p in sorted(Path(self.driver(name).demonstrations_dir).glob("*.json")):
                out.setdefault(p.stem, name)
        return out


def registry(path: str | os.PathLike | None = None) -> RobotRegistry:
    """The robot registry read from ``path`` (default the shipped ``robots/data/robots.toml``)."""
    return RobotRegistry.from_file(REGISTRY_FILE if path is None else path)


def driver(name: str | None = None) -> RobotDriver:
    """The shipped registry's driver of robot ``name`` (None: the default robot)."""
    return registry().driver(name)


__all__ = ["REGISTRY_FILE", "RobotDriver", "RobotRegistry", "registry", "driver"]
