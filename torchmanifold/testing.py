"""Reusable contract checks for manifold models, projections and snakes (used by our tests)."""

from __future__ import annotations

from collections.abc import Callable

import torch


def assert_close(
    actual, expected, *, atol: float = 1e-10, rtol: float = 0.0, msg: str = ""
) -> None:
    """Assert |actual - expected| <= atol + rtol |expected| elementwise; report the max diff."""
    a, e = torch.as_tensor(actual), torch.as_tensor(expected)
    if a.shape != e.shape:
        raise AssertionError(f"{msg} shapes differ: {tuple(a.shape)} vs {tuple(e.shape)}")
    a, e = a.to(torch.float64), e.to(torch.float64)
    diff = (a - e).abs()
    bound = atol + rtol * e.abs()
    if not bool((diff <= bound).all()):
        i = int((diff - bound).argmax())
        raise AssertionError(
            f"{msg} not close: max |diff| = {diff.max().item():.3e} (atol={atol}, rtol={rtol}); "
            f"worst at flat index {i}: {a.reshape(-1)[i].item():.6g} "
            f"vs {e.reshape(-1)[i].item():.6g}"
        )


def check_batched_matches_loop(
    fn: Callable[..., torch.Tensor], *inputs: torch.Tensor, atol: float = 1e-10
) -> None:
    """A batched call equals the same call one row at a time.

    Args:
        fn: maps (B, ...) tensors to a (B, ...) tensor.
        inputs: tensors sharing the batch dimension.
    """
    batched = fn(*inputs)
    rows = torch.cat([fn(*(t[i : i + 1] for t in inputs)) for i in range(len(inputs[0]))])
    assert_close(batched, rows, atol=atol, msg="batched vs loop:")


def check_projection_idempotent(projection, x: torch.Tensor, atol: float) -> None:
    """Projecting a projected point, starting from itself, leaves it where it is."""
    p = projection(x).points
    pp = projection(p, start=p).points
    assert_close(pp, p, atol=atol, msg="projection not idempotent:")


def check_snake_not_shorter_than_chord(
    snake, a: torch.Tensor, b: torch.Tensor, rtol: float = 1e-9
) -> None:
    """A geodesic is no shorter than the straight line between its end points."""
    lengths = snake(a, b).lengths
    chord = (b - a).norm(dim=1)
    short = lengths < chord * (1 - rtol)
    if bool(short.any()):
        i = int(short.nonzero()[0])
        raise AssertionError(
            f"snake {i} shorter than its chord: {lengths[i].item():.6g} < {chord[i].item():.6g}"
        )
