"""The experiments: the paper's Table 1 (cRRT vs mRRT on the KHR-2HV), the trial core that every
experiment shares, the planner registry, the model cache, the report and the CLI.

Names are imported on first use (PEP 562): the CLI's parser loads none of them.
"""

import importlib

_NAMES = {
    "ExperimentConfig": "config",
    "PAPER_TABLE1": "config",
    "PLANNERS": "backends",
    "PlannerSettings": "trial",
    "TaskSetup": "trial",
    "TrialWorker": "trial",
    "prepare_task": "trial",
    "run": "table1",
    "run_trial": "trial",
    "write": "report",
    "table_markdown": "report",
    "relative_changes": "report",
}

__all__ = list(_NAMES)


def __getattr__(name: str):
    if name not in _NAMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
