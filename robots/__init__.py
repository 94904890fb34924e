"""robots: robot-agnostic MuJoCo simulation (robots.sim), the robot registry (robots.registry:
a robot is data), the KHR-2HV humanoid (robots.khr2hv), the 7-DoF arm (robots.arm),
rendering, demonstrations and the Table 1 experiments.

Names are imported on first use (PEP 562), so that ``mrrt --help`` loads neither torch nor
MuJoCo; ``from robots import load`` works as before.
"""

import os

from torchmanifold._lazy import lazy_namespace

os.environ.setdefault("MUJOCO_GL", "egl")  # must precede the first import of mujoco

_NAMES = {
    "load": "khr2hv",
    "Humanoid": "khr2hv",
    "PLANNING_JOINTS": "khr2hv",
    "leg_pose": "khr2hv",
    "Robot": "sim",
    "RobotSpec": "sim",
    "PlacementResult": "sim",
    "Support": "sim",
    "SupportThresholds": "sim",
    "RolloutConfig": "sim",
    "RolloutEvaluator": "sim",
    "RolloutResult": "sim",
    "Kinematics": "sim",
    "LegIK": "sim",
    "step_response": "sim",
    "StepResponse": "sim",
    "ExecutionConfig": "sim",
    "ExecutionResult": "sim",
    "TimedTrajectory": "sim",
    "execute": "sim",
    "execute_trajectory": "sim",
    "time_path": "sim",
    "save_trajectory": "sim",
    "load_trajectory": "sim",
    "Renderer": "render",
    "render_path": "render",
    "filmstrip": "render",
    "save_png": "render",
    "save_gif": "render",
    "render_execution": "render",
    "TaskGoalConfig": "task_goals",
    "TaskGoalResult": "task_goals",
    "TaskSpaceGoal": "task_goals",
    "solve_task_goal": "task_goals",
    "UnreachableGoalError": "task_goals",
    "UnstableGoalError": "task_goals",
    "RobotDriver": "registry",
    "RobotRegistry": "registry",
    "RobotError": "exceptions",
    "InvalidConfigurationError": "exceptions",
    "RenderError": "exceptions",
}
_SUBMODULES = (
    "demonstrations", "exceptions", "experiments", "khr2hv", "arm", "render", "runner", "sim",
    "task_goals", "registry",
)  # fmt: skip

__all__ = list(_NAMES)


__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES, _SUBMODULES)
