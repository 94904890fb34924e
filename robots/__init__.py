"""robots: the KHR-2HV humanoid in MuJoCo, rollout evaluation, kinematics, rendering."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # must precede the first import of mujoco

from .exceptions import InvalidConfigurationError, RenderError, RobotError  # noqa: E402
from .khr2hv import PLANNING_JOINTS, Humanoid, PlacementResult, leg_pose, load  # noqa: E402
from .kinematics import Kinematics  # noqa: E402
from .render import Renderer, filmstrip, render_path, save_gif, save_png  # noqa: E402
from .rollout import RolloutConfig, RolloutEvaluator, RolloutResult  # noqa: E402
from .servo import StepResponse, step_response  # noqa: E402

__all__ = [
    "load",
    "Humanoid",
    "PlacementResult",
    "PLANNING_JOINTS",
    "leg_pose",
    "RolloutConfig",
    "RolloutEvaluator",
    "RolloutResult",
    "Kinematics",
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
