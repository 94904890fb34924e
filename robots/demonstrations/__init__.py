"""Demonstrated motions of the KHR-2HV: step forward, kick, step backward (seed section 5.1)."""

from .data import Demonstrations, load, read, save
from .diagnostics import Diagnostics, diagnose, plot_demonstrations
from .generate import generate, generate_all
from .tasks import TASKS, Keyframe, Task

__all__ = [
    "TASKS",
    "Task",
    "Keyframe",
    "Demonstrations",
    "load",
    "read",
    "save",
    "generate",
    "generate_all",
    "Diagnostics",
    "diagnose",
    "plot_demonstrations",
]
