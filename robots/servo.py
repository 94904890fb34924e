"""Compatibility re-export: the servo model lives in :mod:`robots.sim.servo`, the KHR-2HV's
servo constants in :mod:`robots.khr2hv`."""

from .khr2hv import MAX_SPEED, P_GAIN
from .sim.servo import StepResponse, servo_targets, step_response

__all__ = ["MAX_SPEED", "P_GAIN", "StepResponse", "servo_targets", "step_response"]
