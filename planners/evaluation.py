"""The evaluator protocol that judges expansions, a guard around it, and two analytic evaluators."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
import torch

from .exceptions import InvalidConfigError


@dataclass
class EvaluationResult:
    """Verdicts on a batch of expansions q_from -> q_to.

    Attributes:
        valid: (B,) bool, the motion was judged feasible.
        reasons: B strings, "ok" for valid samples, otherwise why not.
    """

    valid: torch.Tensor
    reasons: list[str] = field(default_factory=list)


@runtime_checkable
class Evaluator(Protocol):
    """Anything with a batched ``evaluate``; the robots package's ``RolloutEvaluator`` is one."""

    def evaluate(self, q_from: torch.Tensor, q_to: torch.Tensor) -> EvaluationResult:
        """Judge B expansions: q_from (B, D), q_to (B, D) -> result with valid (B,)."""
        ...


@dataclass
class GuardedEvaluation:
    """An evaluation result together with the time spent in the evaluator [s]."""

    valid: torch.Tensor
    reasons: list[str]
    seconds: float


def evaluate_guarded(
    evaluator: Evaluator, q_from: torch.Tensor, q_to: torch.Tensor
) -> GuardedEvaluation:
    """Call an evaluator so that its faults never crash or mislead the planner.

    An evaluator that raises, returns the wrong shape, or returns NaN has every sample of the
    call counted invalid, with the fault as the reason.

    Args:
        evaluator: the evaluator.
        q_from: (B, D) start configurations.
        q_to: (B, D) end configurations.
    """
    b = len(q_from)
    t0 = time.perf_counter()
    try:
        res = evaluator.evaluate(q_from, q_to)
    except Exception as e:  # noqa: BLE001  (user code: its fault is the sample's verdict)
        return GuardedEvaluation(
            torch.zeros(b, dtype=torch.bool),
            [f"evaluator raised {type(e).__name__}: {e}"] * b,
            time.perf_counter() - t0,
        )
    dt = time.perf_counter() - t0
    raw = getattr(res, "valid", None)
    try:
        arr = np.asarray(raw.detach().cpu() if isinstance(raw, torch.Tensor) else raw, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (b,):
        shape = None if arr is None else arr.shape
        return GuardedEvaluation(
            torch.zeros(b, dtype=torch.bool),
            [f"evaluator returned valid of shape {shape}, expected ({b},)"] * b,
            dt,
        )
    nan = np.isnan(arr)
    valid = torch.as_tensor((arr != 0) & ~nan)
    reasons = list(getattr(res, "reasons", None) or [])
    if len(reasons) != b:
        reasons = ["ok" if v else "invalid" for v in valid.tolist()]
    reasons = [
        "evaluator returned NaN" if n else r for r, n in zip(reasons, nan.tolist(), strict=True)
    ]
    return GuardedEvaluation(valid, reasons, dt)


class FreeEvaluator:
    """Every expansion is valid: measures the planner's own overhead."""

    def evaluate(self, q_from: torch.Tensor, q_to: torch.Tensor) -> EvaluationResult:
        return EvaluationResult(torch.ones(len(q_from), dtype=torch.bool), ["ok"] * len(q_from))


class RegionEvaluator:
    """Expansions are invalid where any of ``n_checks`` points along the segment is in an
    obstacle region given by a predicate.

    Args:
        blocked: maps (N, D) configurations to (N,) bool, True inside an obstacle.
        n_checks: points checked along each segment, both ends included.
        reason: the reason reported for a blocked segment.
    """

    def __init__(
        self,
        blocked: Callable[[torch.Tensor], torch.Tensor],
        n_checks: int = 5,
        reason: str = "obstacle",
    ):
        if n_checks < 2:
            raise InvalidConfigError(f"n_checks must be >= 2; got {n_checks}")
        self.blocked = blocked
        self.n_checks = n_checks
        self.reason = reason
        self.calls = 0

    def evaluate(self, q_from: torch.Tensor, q_to: torch.Tensor) -> EvaluationResult:
        self.calls += len(q_from)
        s = torch.linspace(0, 1, self.n_checks, dtype=q_from.dtype)[None, :, None]
        pts = q_from[:, None] + s * (q_to - q_from)[:, None]  # (B, n, D)
        hit = self.blocked(pts.reshape(-1, q_from.shape[1])).reshape(len(q_from), -1).any(1)
        return EvaluationResult(~hit, [self.reason if h else "ok" for h in hit.tolist()])
