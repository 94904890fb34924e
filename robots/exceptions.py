"""The exception hierarchy of robots: all its errors derive from RobotError."""


class RobotError(Exception):
    """Base class of all robot errors."""


class InvalidConfigurationError(RobotError, ValueError):
    """A joint configuration has the wrong shape, NaN, or a joint outside its limits."""


class RenderError(RobotError, RuntimeError):
    """Headless rendering is unavailable (no EGL/OSMesa)."""


class ViewerError(RobotError):
    """The viewer cannot do what was asked: a bad setting, a port in use, a file it cannot
    open, or viser missing."""
