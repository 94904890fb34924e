"""planners: cRRT, mRRT, their RRT-Connect variants and the stateful trees (cRRT-state,
mRRT-state) behind one API, with the paper's metrics."""

from .base import TreePlanner
from .config import ManifoldRRTConfig, RRTConfig
from .connect import BidirectionalPlanner, ManifoldRRTConnect, RRTConnect
from .evaluation import (
    EvaluationResult,
    Evaluator,
    FreeEvaluator,
    GuardedEvaluation,
    RegionEvaluator,
    TimeoutEvaluator,
    evaluate_guarded,
)
from .exceptions import InvalidConfigError, InvalidProblemError, PlannerError
from .extend import Counters, Extender, Extension, Step
from .goals import ConfigurationGoal, Goal
from .manifold_rrt import ManifoldRRT
from .metrics import smoothness_nrmse
from .nearest import (
    ChordKDIndex,
    KDTree,
    LinearIndex,
    NearestIndex,
    VectorKDIndex,
    VectorScanIndex,
)
from .plotting import plot_tree
from .problem import PlanningProblem
from .result import PlanMetrics, PlanResult, PlanStatus
from .rrt import RRT
from .shortcut import ShortcutReport, shortcut_path
from .space import (
    CompiledLSMLSpace,
    ManifoldSpace,
    Nearest,
    Space,
    TorchLSMLSpace,
    VectorSpace,
    lsml_space,
)
from .state_tree import (
    Expansion,
    GoalAssessment,
    StatefulEvaluator,
    StateGoal,
    StatePlanResult,
    StateTreeConfig,
    StateTreePlanner,
)
from .step_size import neighbour_step_size
from .stream import RandomStream, RecordedStream
from .termination import (
    AllOf,
    AnyOf,
    IterationLimit,
    Progress,
    SampleLimit,
    SolutionFound,
    Termination,
    TimeLimit,
)
from .tree import Tree

__all__ = [
    "PlanningProblem",
    "Goal",
    "ConfigurationGoal",
    "Space",
    "VectorSpace",
    "ManifoldSpace",
    "TorchLSMLSpace",
    "CompiledLSMLSpace",
    "Nearest",
    "lsml_space",
    "RandomStream",
    "RecordedStream",
    "RRTConfig",
    "ManifoldRRTConfig",
    "RRT",
    "ManifoldRRT",
    "RRTConnect",
    "ManifoldRRTConnect",
    "BidirectionalPlanner",
    "Tree",
    "Extender",
    "Extension",
    "Step",
    "Counters",
    "NearestIndex",
    "LinearIndex",
    "VectorKDIndex",
    "VectorScanIndex",
    "ChordKDIndex",
    "KDTree",
    "Termination",
    "Progress",
    "IterationLimit",
    "SampleLimit",
    "TimeLimit",
    "SolutionFound",
    "AnyOf",
    "AllOf",
    "TreePlanner",
    "PlanResult",
    "PlanMetrics",
    "PlanStatus",
    "Evaluator",
    "EvaluationResult",
    "GuardedEvaluation",
    "FreeEvaluator",
    "RegionEvaluator",
    "TimeoutEvaluator",
    "evaluate_guarded",
    "smoothness_nrmse",
    "shortcut_path",
    "ShortcutReport",
    "neighbour_step_size",
    "plot_tree",
    "StateTreePlanner",
    "StateTreeConfig",
    "StatePlanResult",
    "StatefulEvaluator",
    "StateGoal",
    "GoalAssessment",
    "Expansion",
    "PlannerError",
    "InvalidProblemError",
    "InvalidConfigError",
]
