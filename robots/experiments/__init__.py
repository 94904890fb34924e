"""The experiments: the paper's Table 1 (cRRT vs mRRT, or any registered planners, on each
task's robot), the trial core that every experiment shares (one trial specification and one
failure policy: :mod:`robots.experiments.trial_spec`), the planner registry, the model cache,
the report and the CLI.

Names are imported on first use (PEP 562): the CLI's parser loads none of them.
"""

from torchmanifold._lazy import lazy_namespace

_NAMES = {
    "ExperimentConfig": "config",
    "PAPER_TABLE1": "config",
    "PLANNERS": "planner_registry",
    "DEFAULT_PLANNERS": "planner_choice",
    "PlannerSettings": "trial",
    "TaskSetup": "trial",
    "TrialSpec": "trial_spec",
    "TrialWorker": "trial",
    "prepare_task": "trial",
    "run": "table1",
    "run_trial": "trial",
    "write": "report",
    "table_markdown": "report",
    "relative_changes": "report",
}

__all__ = list(_NAMES)


__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES)
