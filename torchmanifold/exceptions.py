"""The exception hierarchy of torchmanifold: all its errors derive from TorchManifoldError."""


class TorchManifoldError(Exception):
    """Base class of all torchmanifold errors."""


class InvalidArgumentError(TorchManifoldError, ValueError):
    """An argument has a bad value (NaN, non-positive width, a fraction outside [0, 1], ...)."""


class DimensionError(InvalidArgumentError):
    """A tensor has the wrong shape, or d >= D."""


class InsufficientDataError(InvalidArgumentError):
    """Too few points for the requested neighbours or centres."""


class CheckpointError(TorchManifoldError):
    """A checkpoint is damaged, truncated, foreign, or of a newer format version."""
