"""planners: classic RRT (cRRT) and manifold RRT (mRRT) behind one API, with the paper's metrics."""

from .base import TreePlanner
from .config import ManifoldRRTConfig, RRTConfig
from .evaluation import (
    EvaluationResult,
    Evaluator,
    FreeEvaluator,
    GuardedEvaluation,
    RegionEvaluator,
    evaluate_guarded,
)
from .exceptions import InvalidConfigError, InvalidProblemError, PlannerError
from .manifold_rrt import ManifoldRRT
from .metrics import smoothness_nrmse
from .plotting import plot_tree
from .problem import PlanningProblem
from .result import PlanMetrics, PlanResult, PlanStatus
from .rrt import RRT
from .step_size import neighbour_step_size

__all__ = [
    "PlanningProblem",
    "RRTConfig",
    "ManifoldRRTConfig",
    "RRT",
    "ManifoldRRT",
    "TreePlanner",
    "PlanResult",
    "PlanMetrics",
    "PlanStatus",
    "Evaluator",
    "EvaluationResult",
    "GuardedEvaluation",
    "FreeEvaluator",
    "RegionEvaluator",
    "evaluate_guarded",
    "smoothness_nrmse",
    "neighbour_step_size",
    "plot_tree",
    "PlannerError",
    "InvalidProblemError",
    "InvalidConfigError",
]
