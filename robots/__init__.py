"""robots: robot-agnostic MuJoCo simulation (robots.sim), the KHR-2HV humanoid (robots.khr2hv),
rendering, demonstrations and the Table 1 experiments."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # must precede the first import of mujoco

from .exceptions import InvalidConfigurationError, RenderError, RobotError  # noqa: E402
from .khr2hv import PLANNING_JOINTS, Humanoid, leg_pose, load  # noqa: E402
from .render import (  # noqa: E402
    Renderer,
    filmstrip,
    render_execution,
    render_path,
    save_gif,
    save_png,
)
from .sim import (  # noqa: E402
    ExecutionConfig,
    ExecutionResult,
    Kinematics,
    LegIK,
    PlacementResult,
    Robot,
    RobotSpec,
    RolloutConfig,
    RolloutEvaluator,
    RolloutResult,
    StepResponse,
    Support,
    SupportThresholds,
    TimedTrajectory,
    execute,
    execute_trajectory,
    load_trajectory,
    save_trajectory,
    step_response,
    time_path,
)
from .task_goals import (  # noqa: E402
    TaskGoalConfig,
    TaskGoalResult,
    TaskSpaceGoal,
    UnreachableGoalError,
    UnstableGoalError,
    solve_task_goal,
)

__all__ = [
    "load",
    "Humanoid",
    "Robot",
    "RobotSpec",
    "PlacementResult",
    "PLANNING_JOINTS",
    "leg_pose",
    "Support",
    "SupportThresholds",
    "RolloutConfig",
    "RolloutEvaluator",
    "RolloutResult",
    "Kinematics",
    "LegIK",
    "Renderer",
    "render_path",
    "filmstrip",
    "save_png",
    "save_gif",
    "step_response",
    "StepResponse",
    "ExecutionConfig",
    "ExecutionResult",
    "TimedTrajectory",
    "execute",
    "execute_trajectory",
    "time_path",
    "save_trajectory",
    "load_trajectory",
    "render_execution",
    "TaskGoalConfig",
    "TaskGoalResult",
    "TaskSpaceGoal",
    "solve_task_goal",
    "UnreachableGoalError",
    "UnstableGoalError",
    "RobotError",
    "InvalidConfigurationError",
    "RenderError",
]
