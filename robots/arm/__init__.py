"""A Panda-like 7-DoF arm on a table with a box obstacle: its model, tool IK, evaluator, the
carry and wipe tasks with their analytic constraints, and its robot-registry driver.

Names load on first use (PEP 562): the registry reads :mod:`.driver` without MuJoCo."""

from torchmanifold._lazy import lazy_namespace

_NAMES = {
    "ArmEvaluator": "evaluation",
    "ArmEvaluatorConfig": "evaluation",
    "IKConfig": "ik",
    "ToolIK": "ik",
    "rotation_error": "ik",
    **{n: "robot" for n in ("ASSETS", "DH", "FLANGE", "MAX_SPEED", "MODEL_XML", "SCENE_XML",
                            "Arm", "dh_forward", "dh_transform", "load")},
    "JOINTS": "joints",
    "DRIVER": "driver",
    "ArmDriver": "driver",
}  # fmt: skip
_SUBMODULES = ("robot", "joints", "evaluation", "ik", "tasks", "demonstrations", "experiment",
               "execution", "driver")  # fmt: skip

__all__ = list(_NAMES)

__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES, _SUBMODULES)
