"""The evaluator protocol that judges expansions, a guard around it, and two analytic evaluators."""

from __future__ import annotations

import threading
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


class GuardedEvaluation:
    """An evaluation result together with the time spent in the evaluator [s].

    Attributes:
        flags: B Python bools, the verdicts (what the planners' loops read: indexing a tensor
            costs more than the rest of a guarded call).
        reasons: B strings, "ok" or why not.
        seconds: time spent in the evaluator [s].
        result: the evaluator's own result object (what else it reports, e.g. a rollout's
            end support, for :meth:`planners.Goal.check_arrival`), or None where the
            evaluator failed.
    """

    __slots__ = ("flags", "reasons", "seconds", "result", "_valid")

    def __init__(
        self, flags: list[bool], reasons: list[str], seconds: float, result: object | None = None
    ) -> None:
        self.flags, self.reasons, self.seconds, self.result = flags, reasons, seconds, result
        self._valid: torch.Tensor | None = None

    @property
    def valid(self) -> torch.Tensor:
        """(B,) bool tensor of :attr:`flags` (made on first use; a copy of the evaluator's)."""
        if self._valid is None:
            self._valid = torch.tensor(self.flags, dtype=torch.bool).reshape(len(self.flags))
        return self._valid


def evaluate_guarded(
    evaluator: Evaluator, q_from: torch.Tensor, q_to: torch.Tensor
) -> GuardedEvaluation:
    """Call an evaluator so that its faults never crash or mislead the planner.

    An evaluator that raises, returns the wrong shape, returns NaN, or returns a ``valid``
    that cannot be read (its conversion raises) has every sample of the call counted invalid,
    with the fault as the reason. ``reasons`` that are missing, not iterable, or of the wrong
    length are replaced by "ok"/"invalid"; each reason is reported as ``str``.

    The planners pass the evaluator fresh copies, so an evaluator that writes into its inputs
    cannot change the tree; the verdicts are read out as Python bools at once, so an evaluator
    that later writes into its ``valid`` cannot change them. The guard cannot interrupt an
    evaluation that never returns: bound it with :class:`TimeoutEvaluator`, and the whole
    solve with ``max_time_s``.

    Args:
        evaluator: the evaluator.
        q_from: (B, D) start configurations.
        q_to: (B, D) end configurations.
    """
    b = q_from.shape[0]
    t0 = time.perf_counter()

    def invalid(reason: str, dt: float) -> GuardedEvaluation:
        return GuardedEvaluation([False] * b, [reason] * b, dt)

    try:
        res = evaluator.evaluate(q_from, q_to)
    except Exception as e:  # noqa: BLE001  (user code: its fault is the sample's verdict)
        return invalid(f"evaluator raised {type(e).__name__}: {e}", time.perf_counter() - t0)
    dt = time.perf_counter() - t0
    try:
        raw = getattr(res, "valid", None)
    except Exception as e:  # noqa: BLE001  (a valid property that raises)
        return invalid(f"evaluator's valid raised {type(e).__name__}: {e}", dt)
    kind = type(raw)
    if (kind is torch.Tensor and raw.dtype == torch.bool) or (
        kind is np.ndarray and raw.dtype == np.bool_
    ):
        # the common cases, bool verdicts: no NaN to look for (and no autograd history: a
        # bool tensor never requires grad)
        if raw.shape == (b,):
            flags = raw.tolist()
            reasons = _reasons(res, b)
            if reasons is None:
                reasons = ["ok" if v else "invalid" for v in flags]
            return GuardedEvaluation(flags, reasons, dt, res)
    try:
        arr = np.asarray(raw.detach().cpu() if isinstance(raw, torch.Tensor) else raw, dtype=float)
    except (TypeError, ValueError):
        arr = None
    except Exception as e:  # noqa: BLE001  (a valid that raises when read)
        return invalid(f"evaluator's valid raised {type(e).__name__}: {e}", dt)
    if arr is None or arr.shape != (b,):
        shape = None if arr is None else arr.shape
        return invalid(f"evaluator returned valid of shape {shape}, expected ({b},)", dt)
    nan = np.isnan(arr)
    flags = ((arr != 0) & ~nan).tolist()
    reasons = _reasons(res, b)
    if reasons is None:
        reasons = ["ok" if v else "invalid" for v in flags]
    reasons = [
        "evaluator returned NaN" if n else r for r, n in zip(reasons, nan.tolist(), strict=True)
    ]
    return GuardedEvaluation(flags, reasons, dt, res)


def _reasons(res, b: int) -> list[str] | None:
    """The evaluator's B reasons as strings, or None where they are missing, not iterable,
    of another length, or an element's ``str`` raises."""
    try:
        reasons = [str(r) for r in (getattr(res, "reasons", None) or [])]
    except Exception:  # noqa: BLE001  (not iterable, or an element whose str raises)
        return None
    return reasons if len(reasons) == b else None


class TimeoutEvaluator:
    """Bounds each evaluation of a wrapped evaluator to ``timeout_s`` of wall time.

    Python cannot interrupt a call that never returns (a hung simulator step), so each call
    runs in a daemon worker thread and the planner waits at most ``timeout_s`` for it. A call
    that times out counts every sample of the batch invalid, with the reason "evaluator timed
    out after ... s"; its thread is abandoned (it may still finish, or run on in the
    background: a daemon thread never blocks the interpreter's exit) and later calls get a
    new worker. Abandoned work still uses a core and may still touch the evaluator's state,
    so give the wrapper an evaluator that a late call cannot harm, or, where that is not
    possible (a shared MuJoCo data object), bound the evaluation inside the evaluator (for
    MuJoCo: a step budget) or run it in a process that can be killed.

    The thread hand-off costs tens of microseconds per call: negligible against a physics
    rollout, large against an analytic check.

    Args:
        evaluator: the evaluator to bound.
        timeout_s: wall-time limit of one call [s], > 0.
    """

    def __init__(self, evaluator: Evaluator, timeout_s: float) -> None:
        if not callable(getattr(evaluator, "evaluate", None)):
            raise InvalidConfigError(
                "evaluator must have an evaluate(q_from, q_to) method; "
                f"got {type(evaluator).__name__}"
            )
        if (
            isinstance(timeout_s, bool)
            or not isinstance(timeout_s, (int, float))
            or not timeout_s > 0
            or timeout_s == float("inf")
        ):
            raise InvalidConfigError(f"timeout_s must be a finite number > 0; got {timeout_s!r}")
        self.evaluator = evaluator
        self.timeout_s = float(timeout_s)
        self.n_timeouts = 0

    def evaluate(self, q_from: torch.Tensor, q_to: torch.Tensor) -> EvaluationResult:
        box: dict = {}
        done = threading.Event()

        def run() -> None:
            try:
                box["result"] = self.evaluator.evaluate(q_from, q_to)
            except BaseException as e:  # noqa: BLE001  (re-raised in the caller's thread)
                box["error"] = e
            finally:
                done.set()

        threading.Thread(target=run, name="planners-evaluate", daemon=True).start()
        if not done.wait(self.timeout_s):
            self.n_timeouts += 1
            b = len(q_from)
            return EvaluationResult(
                torch.zeros(b, dtype=torch.bool),
                [f"evaluator timed out after {self.timeout_s:g} s"] * b,
            )
        if "error" in box:
            raise box["error"]
        return box["result"]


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
