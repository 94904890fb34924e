"""The KHR-2HV humanoid: assets (``robots/assets/khr2hv``), joint map, planning joints,
standing pose and servo constants, and its robot-registry driver. Its task keyframes live in
``robots.demonstrations.tasks`` for now.

Names load on first use (PEP 562): the registry reads :mod:`.driver` without MuJoCo."""

from torchmanifold._lazy import lazy_namespace

_NAMES = {
    **{n: "robot" for n in ("ASSETS", "MODEL_XML", "SCENE_XML", "MAX_SPEED", "P_GAIN", "spec",
                            "leg_pose", "Humanoid", "PlacementResult", "load")},
    "JOINTS": "joints",
    "PLANNING_JOINTS": "joints",
    "DRIVER": "driver",
    "KHR2HVDriver": "driver",
}  # fmt: skip

__all__ = list(_NAMES)

__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES, ("robot", "joints", "driver"))
