"""The experiments: the paper's Table 1 (cRRT vs mRRT on the KHR-2HV), the trial core that every
experiment shares, the planner registry, the model cache, the report and the CLI."""

from .backends import PLANNERS
from .config import PAPER_TABLE1, ExperimentConfig
from .report import relative_changes, table_markdown, write
from .table1 import run
from .trial import PlannerSettings, TaskSetup, TrialWorker, prepare_task, run_trial

__all__ = [
    "ExperimentConfig",
    "PAPER_TABLE1",
    "PLANNERS",
    "PlannerSettings",
    "TaskSetup",
    "TrialWorker",
    "prepare_task",
    "run",
    "run_trial",
    "write",
    "table_markdown",
    "relative_changes",
]
