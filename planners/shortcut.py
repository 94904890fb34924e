"""Shortcutting a found path: replace a stretch by the space's own steps, each judged.

A post-processing step (OMPL's ``PathSimplifier::shortcutPath``, on the learned manifold for
mRRT): pick two path vertices i < j at random, walk from vertex i to vertex j by the space's
steps (cRRT: a straight segment in steps of ``dx``; mRRT: along the geodesic, by snakes, the
last step landing on vertex j), judge every step with the evaluator in the direction the robot
moves, and keep the walk where all steps are valid and it has fewer vertices than the stretch.
A walk that ends on the path's last vertex (the goal) must also pass the goal's
:meth:`~planners.Goal.check_arrival`. The random pairs come from a stream seeded by the
planner's seed, so the same seed gives the same shortcut path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from .evaluation import evaluate_guarded
from .metrics import smoothness_nrmse
from .stream import RandomStream

SHORTCUT_SEED_OFFSET = 0x5C
"""The shortcut stream's seed is the planner's plus this, so it does not replay the
planner's own numbers."""


@dataclass(frozen=True)
class ShortcutReport:
    """Path metrics before and after shortcutting.

    Attributes:
        path_length_before, path_length_after: vertices on the path.
        smoothness_before, smoothness_after: :func:`planners.smoothness_nrmse` of the path.
        attempts: pairs tried; accepted: shortcuts kept.
        n_evaluated: expansions the evaluator judged (not counted in the plan's samples).
        seconds: wall time of the shortcutting [s].
    """

    path_length_before: int
    path_length_after: int
    smoothness_before: float
    smoothness_after: float
    attempts: int
    accepted: int
    n_evaluated: int
    seconds: float


def _walk(planner, a: np.ndarray, b: np.ndarray, max_steps: int) -> list[np.ndarray] | None:
    """The space's steps from a (D,) to b (D,), landing on b; None where it needs more than
    ``max_steps`` steps or makes no progress."""
    space, dx, tiny = planner.space, planner.config.step_size, planner._tiny()
    q, out = a, []
    while len(out) < max_steps:
        near = space.nearest(b, q[None])
        if near.distance <= dx:
            out.append(b.copy())
            return out
        q_new = space.steer(near, q[None], b, dx)
        if float(np.abs(q_new - q).max()) <= tiny:
            return None
        out.append(q_new)
        q = q_new
    return None


def shortcut_path(planner, path: np.ndarray, attempts: int) -> tuple[np.ndarray, ShortcutReport]:
    """Shortcut a path (T, D) found by ``planner`` (its space, evaluator, goal, bounds, seed).

    Args:
        planner: the planner that found the path.
        path: (T, D) from the start to the goal configuration.
        attempts: pairs of vertices to try.

    Returns:
        The shortcut path (T', D), T' <= T, same first and last vertex, and the report.
    """
    t0 = time.perf_counter()
    pts = [np.array(q, dtype=np.float64) for q in path]
    before = (len(pts), smoothness_nrmse(torch.from_numpy(np.asarray(pts))))
    stream = RandomStream((planner.config.seed + SHORTCUT_SEED_OFFSET) % 2**63)
    lower, upper, goal = planner._lower, planner._upper, planner.problem.goal
    accepted = n_eval = 0
    for _ in range(attempts):
        n = len(pts)
        if n < 3:
            break
        i, j = sorted(min(int(stream.random() * n), n - 1) for _ in range(2))
        if j - i < 2:
            continue
        walk = _walk(planner, pts[i], pts[j], max_steps=j - i - 1)
        if walk is None or len(walk) >= j - i:
            continue
        ok, q = True, pts[i]
        for k, q_new in enumerate(walk):
            if bool(((q_new < lower) | (q_new > upper)).any()):
                ok = False
                break
            ev = evaluate_guarded(
                planner.evaluator,
                torch.from_numpy(q[None].copy()),
                torch.from_numpy(q_new[None].copy()),
            )
            n_eval += 1
            if not ev.flags[0] or (
                j == n - 1 and k == len(walk) - 1 and goal.check_arrival(ev.result) != "ok"
            ):
                ok = False
                break
            q = q_new
        if ok:
            walk[-1] = pts[j]  # bit for bit the vertex it lands on
            pts = pts[: i + 1] + walk + pts[j + 1 :]
            accepted += 1
    out = np.asarray(pts)
    report = ShortcutReport(
        path_length_before=before[0],
        path_length_after=len(out),
        smoothness_before=before[1],
        smoothness_after=smoothness_nrmse(torch.from_numpy(out)),
        attempts=attempts,
        accepted=accepted,
        n_evaluated=n_eval,
        seconds=time.perf_counter() - t0,
    )
    return out, report
