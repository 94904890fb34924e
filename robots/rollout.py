"""Compatibility re-export: the rollout evaluator lives in :mod:`robots.sim.rollout`."""

from .sim.rollout import FULL, RolloutConfig, RolloutEvaluator, RolloutResult, state_offset

__all__ = ["FULL", "RolloutConfig", "RolloutEvaluator", "RolloutResult", "state_offset"]
