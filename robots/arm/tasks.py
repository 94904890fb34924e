"""The arm's two tasks with a known constraint, carry and wipe: their tool paths around the
obstacle, their start/goal queries, and the analytic constraint that only the evaluation uses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..exceptions import RobotError
from .robot import OBSTACLE_GEOM, TABLE_GEOM, Arm


def table_top(arm: Arm) -> float:
    """The table top's height, from the model [m]."""
    g = arm.model.geom(TABLE_GEOM)
    return float(g.pos[2] + g.size[2])


def obstacle_centre(arm: Arm) -> np.ndarray:
    """(2,) the obstacle's centre on the table, from the model [m]."""
    return arm.model.geom(OBSTACLE_GEOM).pos[:2].copy()


@dataclass(frozen=True)
class Loop:
    """A closed tool path around the obstacle on a horizontal plane: the superellipse
    |x|^n / rx^n + |y|^n / ry^n = 1 relative to the obstacle's centre (n = 2: an ellipse,
    larger n: a rounded rectangle), parametrised by the angle theta [rad] (theta = 0 behind
    the obstacle, +x; pi/2 on its left, +y).

    Attributes:
        rx, ry: half sizes [m].
        n: the exponent, >= 2.
    """

    rx: float
    ry: float
    n: float = 2.0

    def point(self, theta) -> np.ndarray:
        """(..., 2) points of the loop at angles theta (...) [rad], relative to the obstacle's
        centre [m]."""
        c, s = np.cos(theta), np.sin(theta)
        e = 2.0 / self.n
        return np.stack(
            [self.rx * np.sign(c) * np.abs(c) ** e, self.ry * np.sign(s) * np.abs(s) ** e],
            axis=-1,
        )


@dataclass(frozen=True)
class Stroke:
    """One demonstration: a loop traversed from theta0 to theta1 [rad]."""

    label: str
    loop: Loop
    theta0: float
    theta1: float


@dataclass(frozen=True)
class Query:
    """A planning problem of a task: tool positions on the task's plane at both ends, relative
    to the obstacle's centre [m]."""

    label: str
    start: tuple[float, float]
    goal: tuple[float, float]


@dataclass(frozen=True)
class ArmTask:
    """A task of the arm: the tool moves on a horizontal plane at a fixed orientation (the home
    pose's: tool axis pointing down) around the obstacle.

    Attributes:
        name: "carry" or "wipe".
        description: what the task does.
        height: the tool site's height above the table top on the task's plane [m].
        press: the servos are commanded this far below the plane [m] (wipe: pressing the pad
            onto the table; 0 for carry).
        strokes: the demonstrations.
        queries: start/goal problems whose straight joint-space edge the obstacle blocks.
        allowed_contacts: geom pairs the task's evaluator lets touch.
        constraint: "upright" (the tool axis vertical: the tilt is the violation) or "flat"
            (height and orientation fixed: height error and orientation error).
    """

    name: str
    description: str
    height: float
    press: float
    strokes: tuple[Stroke, ...]
    queries: tuple[Query, ...]
    allowed_contacts: tuple[tuple[str, str], ...]
    constraint: str

    def plane_point(self, arm: Arm, xy) -> np.ndarray:
        """(..., 2) tool positions on the plane relative to the obstacle's centre -> (..., 3)
        world positions [m]."""
        xy = np.asarray(xy, dtype=float) + obstacle_centre(arm)
        z = np.full(xy.shape[:-1] + (1,), table_top(arm) + self.height)
        return np.concatenate([xy, z], axis=-1)


def _loops(*sizes: tuple[float, float], n: float) -> tuple[Stroke, ...]:
    """One demonstration per loop size (rx, ry) [m], nearest the obstacle first: the whole loop
    from the obstacle's right (-y) behind it, past its left and in front of it back to its
    right. Three nested loops, the innermost close to the obstacle, sample the band that paths
    around it cross (a path that cuts close to the obstacle stays near a demonstration); a
    whole loop is one trajectory, so that the training graph's cross-trajectory neighbours
    join nearby loops only, never the obstacle's front to its back."""
    names = ("innermost", "inner", "outer")
    h = math.pi / 2
    return tuple(
        Stroke(f"{names[i]} loop", Loop(rx, ry, n), -h, 3 * h) for i, (rx, ry) in enumerate(sizes)
    )


def _queries(loop: Loop) -> tuple[Query, ...]:
    """Start/goal pairs on the loop between the demonstrated ones, on opposite sides of the
    obstacle: across it, diagonally both ways, and from its front to behind it."""

    def at(deg: float, scale: float = 1.0) -> tuple[float, float]:
        p = Loop(loop.rx * scale, loop.ry * scale, loop.n).point(math.radians(deg))
        return (float(p[0]), float(p[1]))

    return (
        Query("left to right", at(90), at(-90)),
        Query("front-left to behind-right", at(135, 0.92), at(-45, 1.08)),
        Query("behind-left to front-right", at(45, 1.08), at(-135, 0.92)),
        Query("front to behind", at(180), at(0)),
    )


CARRY = ArmTask(
    name="carry",
    description="carry a cup upright (tool axis vertical) at 5 cm above the table around the "
    "obstacle, on three nested loops",
    height=0.05,
    press=0.0,
    strokes=_loops((0.10, 0.10), (0.14, 0.14), (0.20, 0.20), n=2.0),
    queries=_queries(Loop(0.17, 0.17, 2.0)),
    allowed_contacts=(),
    constraint="upright",
)

WIPE = ArmTask(
    name="wipe",
    description="wipe the table with the pad pressed flat on it (height and orientation "
    "fixed) around the obstacle, on three nested loops",
    height=0.0,
    press=0.001,
    strokes=_loops((0.094, 0.108), (0.13, 0.15), (0.19, 0.21), n=4.0),
    queries=_queries(Loop(0.16, 0.18, 4.0)),
    allowed_contacts=(("pad", TABLE_GEOM),),
    constraint="flat",
)

TASKS = {t.name: t for t in (CARRY, WIPE)}
"""The arm's tasks by name."""


def task(name: str) -> ArmTask:
    """The arm task called ``name``.

    Raises:
        RobotError: no such task.
    """
    try:
        return TASKS[name]
    except KeyError:
        raise RobotError(f"unknown arm task {name!r}; choose one of {sorted(TASKS)}") from None


# ------------------------------------------------------------------------- the constraints


def tool_rotation(arm: Arm) -> np.ndarray:
    """(3, 3) the tasks' tool orientation: the home pose's (tool axis pointing down)."""
    return arm.tool_pose(arm.home)[1]


@dataclass(frozen=True)
class Violation:
    """How far configurations are from a task's true constraint.

    Attributes:
        values: {quantity: (N,) values}: carry "tilt_deg" (angle of the tool axis from the
            downward vertical [deg]); wipe "height_mm" (|tool site height - table top| [mm])
            and "orientation_deg" (angle of the rotation from the task's tool orientation to
            the tool's [deg]).
        primary: the quantity the tasks are judged by ("tilt_deg" or "height_mm").
    """

    values: dict[str, np.ndarray]
    primary: str

    def max(self, quantity: str | None = None) -> float:
        return float(self.values[quantity or self.primary].max())

    def mean(self, quantity: str | None = None) -> float:
        return float(self.values[quantity or self.primary].mean())

    def summary(self) -> dict[str, dict[str, float]]:
        """{quantity: {"max": ..., "mean": ...}}."""
        return {k: {"max": float(v.max()), "mean": float(v.mean())} for k, v in self.values.items()}


def densify(path, resolution: float) -> np.ndarray:
    """The configurations executed along a path of straight edges, at most ``resolution`` apart
    in every joint (the evaluator's rule; both ends of each edge included).

    Args:
        path: (T, D) path vertices [rad].
        resolution: largest joint step [rad], > 0.

    Returns:
        (N, D) configurations [rad].
    """
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or len(p) < 1:
        raise RobotError(f"path must have shape (T, D) with T >= 1; got {p.shape}")
    if not resolution > 0:
        raise RobotError(f"resolution must be > 0; got {resolution!r}")
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:], strict=True):
        n = max(1, int(math.ceil(float(np.abs(b - a).max()) / resolution)))
        s = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + s * (b - a))
    return np.concatenate(out)


def violation(arm: Arm, t: ArmTask, path, resolution: float = 0.02) -> Violation:
    """The task's true constraint violation along a path (the evaluation only; no planner
    sees it).

    Args:
        arm: the arm.
        t: the task.
        path: (T, 7) configurations [rad], the vertices of straight edges.
        resolution: the edges are measured at most this far apart in every joint [rad].

    Returns:
        A :class:`Violation` with N >= T values per quantity.
    """
    q = densify(path, resolution)
    pos, rot = arm.tool_pose(q)
    if t.constraint == "upright":
        axis = rot[:, :, 2]  # (N, 3) the tool axis; atan2 keeps small angles exact
        tilt = np.degrees(np.arctan2(np.hypot(axis[:, 0], axis[:, 1]), -axis[:, 2]))
        return Violation({"tilt_deg": tilt}, "tilt_deg")
    r0 = tool_rotation(arm)
    rel = np.einsum("ji,njk->nik", r0, rot)  # (N, 3, 3) r0^T r
    orient = np.empty(len(rel))
    quat = np.empty(4)
    for k, r in enumerate(rel):
        mujoco.mju_mat2Quat(quat, r.ravel())
        orient[k] = 2.0 * np.arctan2(np.linalg.norm(quat[1:]), abs(quat[0]))
    orient = np.degrees(orient)
    height = 1e3 * np.abs(pos[:, 2] - (table_top(arm) + t.height))
    return Violation({"height_mm": height, "orientation_deg": orient}, "height_mm")


__all__ = [
    "table_top",
    "obstacle_centre",
    "Loop",
    "Stroke",
    "Query",
    "ArmTask",
    "CARRY",
    "WIPE",
    "TASKS",
    "task",
    "tool_rotation",
    "Violation",
    "densify",
    "violation",
]
