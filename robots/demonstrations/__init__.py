"""Demonstrated motions of the KHR-2HV: step, kick, backstep, walk; their file format, families."""

from .data import (
    DemonstrationFormatError,
    Demonstrations,
    from_csv,
    load,
    load_demonstrations,
    load_family,
    read,
    save,
)
from .diagnostics import Diagnostics, diagnose, plot_demonstrations
from .families import FAMILIES, FamilySpec, generate_family
from .generation import generate, generate_all
from .task import TARGETS, Task, TaskTarget, as_task
from .tasks import MOTIONS, TASKS, Keyframe, MotionSpec

__all__ = [
    "Task",
    "TaskTarget",
    "TARGETS",
    "as_task",
    "FAMILIES",
    "FamilySpec",
    "generate_family",
    "TASKS",
    "MOTIONS",
    "MotionSpec",
    "Keyframe",
    "Demonstrations",
    "DemonstrationFormatError",
    "load",
    "load_demonstrations",
    "load_family",
    "from_csv",
    "read",
    "save",
    "generate",
    "generate_all",
    "Diagnostics",
    "diagnose",
    "plot_demonstrations",
]
