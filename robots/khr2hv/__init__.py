"""The KHR-2HV humanoid: assets (``robots/assets/khr2hv``), joint map, planning joints,
standing pose and servo constants. Its task keyframes live in ``robots.demonstrations.tasks``
for now."""

from .robot import (
    ASSETS,
    JOINTS,
    MAX_SPEED,
    MODEL_XML,
    P_GAIN,
    PLANNING_JOINTS,
    SCENE_XML,
    Humanoid,
    PlacementResult,
    leg_pose,
    load,
    spec,
)

__all__ = [
    "ASSETS",
    "MODEL_XML",
    "SCENE_XML",
    "MAX_SPEED",
    "P_GAIN",
    "JOINTS",
    "PLANNING_JOINTS",
    "spec",
    "leg_pose",
    "Humanoid",
    "PlacementResult",
    "load",
]
