"""Argument checks shared by torchmanifold's public functions; each raises a named, valued error."""

from __future__ import annotations

import math

import torch

from .exceptions import DimensionError, InvalidArgumentError


def as_points(
    name: str,
    x,
    dim: int | None = None,
    dtype: torch.dtype | None = None,
    device: torch.device | str | None = None,
) -> torch.Tensor:
    """Return ``x`` as a finite real (N, D) tensor, or raise naming ``name``.

    Args:
        name: argument name used in error messages.
        x: array-like of shape (N, D); complex values are rejected, not truncated.
        dim: required D, if any.
        dtype: dtype to convert to (default: keep floating dtype, else float64). The finite check
            runs after the conversion, so values that overflow the dtype are caught.
        device: device to move the result to, after the checks (default: leave where it is).
    """
    try:
        t = torch.as_tensor(x)
    except (TypeError, ValueError, RuntimeError) as e:
        raise InvalidArgumentError(
            f"{name} must be a real (N, D) array; got {type(x).__name__}: {e}"
        ) from e
    if t.is_complex():
        raise InvalidArgumentError(
            f"{name} must be real; got complex dtype {t.dtype} (the imaginary part would be lost)"
        )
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
    if device is not None:
        t = t.to(device)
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


def positive_int(name: str, value: int, minimum: int = 1, below: int | None = None) -> int:
    """Raise unless ``value`` is an int >= ``minimum`` (and < ``below``, if given)."""
    bad = isinstance(value, bool) or not isinstance(value, int) or value < minimum
    if not bad and below is not None and value >= below:
        bad = True
    if bad:
        rng = f">= {minimum}" if below is None else f"in [{minimum}, {_power(below)})"
        raise InvalidArgumentError(f"{name} must be an integer {rng}; got {value!r}")
    return value


#: Dtypes that training and checkpoints support.
FLOAT_DTYPES = {"float32": torch.float32, "float64": torch.float64}


def float_dtype(name: str, value) -> torch.dtype:
    """Raise unless ``value`` is torch.float32 or torch.float64 (half precision and integers are
    not supported: the Cholesky solves need float32 at least)."""
    if value not in FLOAT_DTYPES.values():
        raise InvalidArgumentError(f"{name} must be torch.float32 or torch.float64; got {value!r}")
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


def _power(n: int) -> str:
    """``2**63`` for a power of two above 2**16, else the number."""
    if n > 2**16 and n & (n - 1) == 0:
        return f"2**{n.bit_length() - 1}"
    return str(n)
