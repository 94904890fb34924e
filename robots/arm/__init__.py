"""A Panda-like 7-DoF arm on a table with a box obstacle: its model, tool IK, evaluator, and the
carry and wipe tasks with their analytic constraints."""

from .evaluation import ArmEvaluator, ArmEvaluatorConfig
from .ik import IKConfig, ToolIK, rotation_error
from .robot import (
    ASSETS,
    DH,
    FLANGE,
    JOINTS,
    MAX_SPEED,
    MODEL_XML,
    SCENE_XML,
    Arm,
    dh_forward,
    dh_transform,
    load,
)

__all__ = [
    "ASSETS",
    "MODEL_XML",
    "SCENE_XML",
    "JOINTS",
    "MAX_SPEED",
    "DH",
    "FLANGE",
    "dh_transform",
    "dh_forward",
    "Arm",
    "load",
    "IKConfig",
    "ToolIK",
    "rotation_error",
    "ArmEvaluator",
    "ArmEvaluatorConfig",
]
