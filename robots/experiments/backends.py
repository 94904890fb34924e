"""Deprecated name of :mod:`robots.experiments.planner_registry` (the planner registry), kept so
that code importing ``robots.experiments.backends`` still works; "backend" now names only the
runner's execution backend (``--runner local|ray``) and mRRT's compute path."""

from .planner_registry import PLANNERS, PlannerFunction, get  # noqa: F401

Backend = PlannerFunction
"""Deprecated name of :data:`robots.experiments.planner_registry.PlannerFunction`."""

__all__ = ["PLANNERS", "PlannerFunction", "get"]
