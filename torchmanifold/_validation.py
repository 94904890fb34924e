"""Argument checks shared by torchmanifold's public functions; each raises a named, valued error."""

from __future__ import annotations

import math

import torch

from .exceptions import DimensionError, InvalidArgumentError


def as_points(
    name: str, x, dim: int | None = None, dtype: torch.dtype | None = None
) -> torch.Tensor:
    """Return ``x`` as a finite (N, D) tensor, or raise naming ``name``.

    Args:
        name: argument name used in error messages.
        x: array-like of shape (N, D).
        dim: required D, if any.
        dtype: dtype to convert to (default: keep floating dtype, else float64).
    """
    t = torch.as_tensor(x)
    if dtype is not None:
        t = t.to(dtype)
    elif not t.is_floating_point():
        t = t.to(torch.float64)
    if t.dim() != 2:
        raise DimensionError(f"{name} must have shape (N, D); got shape {tuple(t.shape)}")
    if dim is not None and t.shape[1] != dim:
        raise DimensionError(
            f"{name} must have D={dim} columns to match the model; got shape {tuple(t.shape)}"
        )
    if t.shape[0] == 0:
        raise DimensionError(f"{name} is empty; got shape {tuple(t.shape)}")
    finite = torch.isfinite(t)
    if not bool(finite.all()):
        bad = (~finite).nonzero()[0].tolist()
        raise InvalidArgumentError(
            f"{name} contains NaN or inf, first at index {tuple(bad)}: {t[tuple(bad)].item()}"
        )
    return t


def positive(name: str, value: float) -> float:
    """Raise unless ``value`` is a finite number > 0."""
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InvalidArgumentError(f"{name} must be a finite number > 0; got {value!r}")
    return float(value)


def non_negative(name: str, value: float) -> float:
    """Raise unless ``value`` is a finite number >= 0."""
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise InvalidArgumentError(f"{name} must be a finite number >= 0; got {value!r}")
    return float(value)


def positive_int(name: str, value: int, minimum: int = 1) -> int:
    """Raise unless ``value`` is an int >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InvalidArgumentError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return value


def fraction(name: str, value: float, *, open_right: bool = False) -> float:
    """Raise unless ``value`` is in [0, 1] (or [0, 1) with ``open_right``)."""
    hi_ok = value < 1 if open_right else value <= 1
    if not isinstance(value, (int, float)) or not (0 <= value and hi_ok):
        rng = "[0, 1)" if open_right else "[0, 1]"
        raise InvalidArgumentError(f"{name} must be in {rng}; got {value!r}")
    return float(value)


def choice(name: str, value: str, options: tuple[str, ...]) -> str:
    """Raise unless ``value`` is one of ``options``."""
    if value not in options:
        raise InvalidArgumentError(f"{name} must be one of {options}; got {value!r}")
    return value
