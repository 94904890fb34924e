"""Robot-agnostic simulation: a model handle for any floating-base MJCF (:class:`Robot` from a
:class:`RobotSpec`), rollout evaluation, kinematics, leg IK and the servo model.

Nothing here knows a particular robot: every fact comes from the ``MjModel`` or the spec's names
(``tests/test_boundaries.py`` imports this package with every robot package blocked).
"""

from .execution import (
    ExecutionConfig,
    ExecutionResult,
    TimedTrajectory,
    execute,
    execute_trajectory,
    load_trajectory,
    relative_swing,
    save_trajectory,
    swing_position,
    time_path,
)
from .ik import LegIK
from .kinematics import Kinematics
from .model import FootSpec, PlacementResult, Robot, RobotSpec
from .rollout import FULL, RolloutConfig, RolloutEvaluator, RolloutResult, state_offset
from .servo import StepResponse, servo_targets, step_response
from .support import SIDES, SUPPORT, BySide, EndSupport, Support, SupportThresholds

__all__ = [
    "ExecutionConfig",
    "ExecutionResult",
    "TimedTrajectory",
    "execute",
    "execute_trajectory",
    "time_path",
    "save_trajectory",
    "load_trajectory",
    "relative_swing",
    "swing_position",
    "Robot",
    "RobotSpec",
    "FootSpec",
    "PlacementResult",
    "Support",
    "EndSupport",
    "SupportThresholds",
    "SUPPORT",
    "SIDES",
    "BySide",
    "RolloutConfig",
    "RolloutEvaluator",
    "RolloutResult",
    "FULL",
    "state_offset",
    "Kinematics",
    "LegIK",
    "servo_targets",
    "step_response",
    "StepResponse",
]
