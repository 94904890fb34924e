"""Demonstrated motions of the KHR-2HV: step, kick, backstep, walk; their file format, families.

Names are imported on first use (PEP 562); :mod:`.names` holds the shipped names without NumPy.
"""

from torchmanifold._lazy import lazy_namespace

_NAMES = {
    "Task": "task",
    "TaskTarget": "task",
    "TARGETS": "task",
    "as_task": "task",
    "FAMILIES": "families",
    "FamilySpec": "families",
    "generate_family": "families",
    "TASKS": "tasks",
    "MOTIONS": "tasks",
    "MotionSpec": "tasks",
    "Keyframe": "tasks",
    "Demonstrations": "data",
    "DemonstrationFormatError": "data",
    "load": "data",
    "load_demonstrations": "data",
    "load_family": "data",
    "from_csv": "data",
    "read": "data",
    "save": "data",
    "generate": "generation",
    "generate_all": "generation",
    "Diagnostics": "diagnostics",
    "diagnose": "diagnostics",
    "plot_demonstrations": "diagnostics",
}

__all__ = list(_NAMES)


__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES)
