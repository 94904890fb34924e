"""The experiments: the paper's Table 1 (cRRT vs mRRT on the KHR-2HV), its planner registry,
report and CLI (``mrrt-table1``, ``python -m robots.experiments``)."""

from .backends import PLANNERS, register
from .config import PAPER_TABLE1, ExperimentConfig
from .report import relative_changes, table_markdown, write
from .table1 import TaskSetup, prepare_task, run, run_trial

__all__ = [
    "ExperimentConfig",
    "PAPER_TABLE1",
    "PLANNERS",
    "register",
    "TaskSetup",
    "prepare_task",
    "run",
    "run_trial",
    "write",
    "table_markdown",
    "relative_changes",
]
