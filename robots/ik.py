"""Compatibility re-export: leg IK lives in :mod:`robots.sim.ik`."""

from .sim.ik import LegIK

__all__ = ["LegIK"]
