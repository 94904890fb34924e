"""The exception hierarchy of planners: all its errors derive from PlannerError."""


class PlannerError(Exception):
    """Base class of all planner errors."""


class InvalidProblemError(PlannerError, ValueError):
    """A planning problem is malformed: wrong dimension, NaN, start or goal outside the bounds."""


class InvalidConfigError(PlannerError, ValueError):
    """A planner setting is out of range (negative step, goal bias outside [0, 1], ...)."""
