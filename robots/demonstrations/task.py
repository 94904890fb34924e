"""`Task`: a task as data: its demonstrations, optionally its keyframes and task-space target."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import RobotError
from .data import Demonstrations, load_demonstrations
from .tasks import MOTIONS, MotionSpec

FEET = ("l", "r")
SUPPORTS = ("double", "left", "right")


@dataclass(frozen=True)
class TaskTarget:
    """What a goals experiment varies: the swing foot's placement relative to the stance foot.

    The target for a parameter value p is the swing sole's position in the stance sole's frame
    at the end of the motion, displaced by ``p * direction`` from where ``p = 0`` would put it.

    Attributes:
        swing_foot: the foot that is placed, "l" or "r".
        stance_foot: the foot the robot stands on, whose sole frame holds the target ("l"/"r").
        end_support: the support phase the motion must end in ("double", "left", "right").
        parameter: the varied scalar's name ("step_length").
        unit: its unit ("m").
        direction: (3,) unit vector in the stance sole's frame along which the parameter moves
            the swing foot (x forward, y left, z up).
        nominal: the original demonstration's (commanded) value [unit], or None.
    """

    swing_foot: str
    stance_foot: str
    end_support: str
    parameter: str
    unit: str = "m"
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    nominal: float | None = None

    def __post_init__(self) -> None:
        for name in ("swing_foot", "stance_foot"):
            if getattr(self, name) not in FEET:
                raise RobotError(f"{name} must be one of {FEET}; got {getattr(self, name)!r}")
        if self.swing_foot == self.stance_foot:
            raise RobotError(f"swing_foot and stance_foot are both {self.swing_foot!r}")
        if self.end_support not in SUPPORTS:
            raise RobotError(f"end_support must be one of {SUPPORTS}; got {self.end_support!r}")
        if not isinstance(self.parameter, str) or not self.parameter:
            raise RobotError(f"parameter must be a non-empty name; got {self.parameter!r}")
        d = tuple(float(v) for v in self.direction)
        if len(d) != 3 or not all(map(math.isfinite, d)) or abs(math.hypot(*d) - 1) > 1e-9:
            raise RobotError(f"direction must be a (3,) unit vector; got {self.direction!r}")
        object.__setattr__(self, "direction", d)
        if self.nominal is not None and not math.isfinite(self.nominal):
            raise RobotError(f"nominal must be finite or None; got {self.nominal!r}")

    def displacement(self, value: float) -> np.ndarray:
        """(3,) the swing foot's displacement for a parameter value, stance-sole frame [m]."""
        return float(value) * np.asarray(self.direction)


@dataclass(frozen=True, eq=False)
class Task:
    """A task as data: what an experiment needs, whether shipped or brought by a user.

    Attributes:
        name: task name (used in reports and file names).
        demonstrations: the demonstrations, original first; its ``start``/``goal`` are the
            planning problem's ends.
        motion: the keyframes the demonstrations were played from, or None (e.g. imported).
        target: the task-space target definition, or None (no goals experiment).
        generator: builds the keyframes for a target parameter value (a family's generator),
            or None.
    """

    name: str
    demonstrations: Demonstrations
    motion: MotionSpec | None = None
    target: TaskTarget | None = None
    generator: Callable[[float], MotionSpec] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise RobotError(f"a task needs a non-empty name; got {self.name!r}")
        if not isinstance(self.demonstrations, Demonstrations):
            raise RobotError(
                f"demonstrations must be Demonstrations; got {type(self.demonstrations).__name__}"
            )
        if self.target is not None and self.motion is not None:
            if self.target.end_support != self.motion.end_support:
                raise RobotError(
                    f"task {self.name!r}: the target ends in {self.target.end_support!r} "
                    f"support, the keyframes in {self.motion.end_support!r}"
                )

    @property
    def robot(self) -> str:
        """The registered robot the task is of (its demonstrations')."""
        return self.demonstrations.robot

    @property
    def start(self) -> np.ndarray:
        """(dim,) the original's first point."""
        return self.demonstrations.start

    @property
    def goal(self) -> np.ndarray:
        """(dim,) the original's last point."""
        return self.demonstrations.goal

    @property
    def end_support(self) -> str | None:
        """The support phase the task ends in, where known."""
        if self.target is not None:
            return self.target.end_support
        if self.motion is not None:
            return self.motion.end_support
        return self.demonstrations.metadata.get("end_support")

    @classmethod
    def from_file(
        cls,
        path: str | os.PathLike,
        name: str | None = None,
        motion: MotionSpec | None = None,
        target: TaskTarget | None = None,
    ) -> Task:
        """A task from a demonstration file (its name: the file's ``task`` unless given; its
        keyframes: those recorded in the file's metadata unless given)."""
        demos = load_demonstrations(path)
        return cls(name or demos.task, demos, motion or demos.motion(), target)

    @classmethod
    def shipped(cls, name: str) -> Task:
        """A shipped task ("step", "kick", "backstep", "walk") with its keyframes and target."""
        if name not in MOTIONS:
            raise RobotError(f"unknown task {name!r}; choose one of {sorted(MOTIONS)}")
        from .families import FAMILIES

        family = FAMILIES.get(name)
        return cls(
            name,
            load_demonstrations(name),
            MOTIONS[name],
            TARGETS[name],
            family.motion if family is not None else None,
        )


TARGETS = {
    "step": TaskTarget("l", "r", "double", "step_length", nominal=0.04),
    "kick": TaskTarget("l", "r", "right", "kick_reach", nominal=0.06),
    "backstep": TaskTarget(
        "l", "r", "double", "backstep_length", direction=(-1, 0, 0), nominal=0.04
    ),
    "walk": TaskTarget("r", "l", "double", "walk_swing", nominal=0.06),
}
"""Task-space targets of the shipped tasks (values: commanded sole offsets, see ``families``)."""


def as_task(task: Task | str | os.PathLike) -> Task:
    """A `Task` from a Task, a shipped task's name (any registered robot's), or a
    demonstration file's path."""
    if isinstance(task, Task):
        return task
    s = os.fspath(task)
    if isinstance(s, str) and s in MOTIONS:
        return Task.shipped(s)
    if isinstance(s, str) and "/" not in s and os.sep not in s and not s.endswith(".json"):
        from ..registry import registry

        found = registry().shipped_task(s)
        if found is not None:
            return Task.from_file(found[1])
    return Task.from_file(s)
