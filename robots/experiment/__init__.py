"""The experiment that reproduces the paper's Table 1 (cRRT vs mRRT on the KHR-2HV)."""

from .config import PAPER_TABLE1, ExperimentConfig
from .report import relative_changes, table_markdown, write
from .run import TaskSetup, prepare_task, run, run_trial

__all__ = [
    "ExperimentConfig",
    "PAPER_TABLE1",
    "TaskSetup",
    "prepare_task",
    "run",
    "run_trial",
    "write",
    "table_markdown",
    "relative_changes",
]
