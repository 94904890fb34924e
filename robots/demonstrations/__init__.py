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
from .generate import generate, generate_all
from .tasks import TASKS, Keyframe, MotionSpec

__all__ = [
    "TASKS",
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
