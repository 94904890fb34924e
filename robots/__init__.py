"""robots: robot-agnostic MuJoCo simulation (robots.sim), the KHR-2HV humanoid (robots.khr2hv),
rendering, demonstrations and the Table 1 experiments."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # must precede the first import of mujoco

from .exceptions import InvalidConfigurationError, RenderError, RobotError  # noqa: E402
from .khr2hv import PLANNING_JOINTS, Humanoid, leg_pose, load  # noqa: E402
from .render import Renderer, filmstrip, render_path, save_gif, save_png  # noqa: E402
from .sim import (  # noqa: E402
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
    step_response,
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
    "RobotError",
    "InvalidConfigurationError",
    "RenderError",
]
