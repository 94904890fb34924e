"""The arm tasks' true constraints as analytic functions F(q) = 0 with exact Jacobians, for
planners that plan on a known constraint (OMPL's projected planners: the anchor that mRRT's
learned manifold is measured against). Only evaluation-side planners see them; mRRT never does.

- carry ("upright"): the tool axis vertical, F(q) = (a_x, a_y) with a the tool site's z axis
  in the world frame [unit vector components]; a 5-D manifold of the 7-D joint space. Its
  zero set also holds the axis pointing up; projections start near the task's axis-down poses.
- wipe ("flat"): the tool on the table plane at the task's fixed orientation, F(q) = (z - z0,
  e) with z the tool site's height [m], z0 the plane's, and e = 1/2 sum_c r_c x r0_c [rad for
  small errors] the orientation error of the tool frame's columns r_c against the task's
  r0_c; a 3-D manifold.

Jacobians come from MuJoCo's site Jacobian (``mj_jacSite``: exact, no differences): the tool
frame's columns move as dr_c/dq_j = w_j x r_c with w_j the angular Jacobian's column j.
"""

from __future__ import annotations

import mujoco
import numpy as np

from planners.ompl import AnalyticConstraint

from ..exceptions import RobotError
from .robot import Arm
from .tasks import ArmTask, table_top, tool_rotation

TOLERANCE = 1e-6
"""||F|| at which a configuration satisfies the constraint: 1 um of height, 1e-6 of the axis
components / orientation error (2e-4 degrees)."""


def _skew(v: np.ndarray) -> np.ndarray:
    """(3, 3) K with u @ K = u x v for rows u (np.cross is slow on small arrays)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class _ToolFrame:
    """The tool site's height, rotation and Jacobians at a configuration, on a MjData of its
    own (the arm's and the evaluator's are never disturbed). A projection asks for F and J at
    the same point in turn, so the last point's kinematics are kept."""

    def __init__(self, arm: Arm) -> None:
        self.arm = arm
        self.data = mujoco.MjData(arm.model)
        self._jp = np.zeros((3, arm.model.nv))
        self._jr = np.zeros((3, arm.model.nv))
        self._key: bytes | None = None

    def at(self, q: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """At q (7,) [rad]: the tool height [m], its (3, 3) rotation, and the (3, 7)
        positional [m/rad] and angular [rad/rad] site Jacobians."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        key = q.tobytes()
        if key != self._key:
            m, d, s, arm = self.arm.model, self.data, self.arm.tool_site, self.arm
            d.qpos[arm.qpos_index] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, self._jp, self._jr, s)
            self._z = float(d.site_xpos[s][2])
            self._rot = d.site_xmat[s].reshape(3, 3).copy()
            self._jpd = self._jp[:, arm.dof_index].copy()
            self._jrd = self._jr[:, arm.dof_index].copy()
            self._key = key
        return self._z, self._rot, self._jpd, self._jrd


def carry_constraint(arm: Arm, tolerance: float = TOLERANCE) -> AnalyticConstraint:
    """The carry task's constraint: the tool axis vertical (2 residuals on 7 joints)."""
    frame = _ToolFrame(arm)

    def function(q: np.ndarray) -> np.ndarray:
        return frame.at(q)[1][:2, 2].copy()

    def jacobian(q: np.ndarray) -> np.ndarray:
        _, rot, _, jr = frame.at(q)
        return (jr.T @ _skew(rot[:, 2])).T[:2]  # d a / dq_j = w_j x a

    return AnalyticConstraint(
        function, arm.dim, 2, jacobian, tolerance, name="carry: tool axis vertical"
    )


def wipe_constraint(arm: Arm, task: ArmTask, tolerance: float = TOLERANCE) -> AnalyticConstraint:
    """The wipe task's constraint: the tool at the plane's height with the task's orientation
    (4 residuals on 7 joints)."""
    frame = _ToolFrame(arm)
    z0 = table_top(arm) + task.height
    r0 = tool_rotation(arm)

    def function(q: np.ndarray) -> np.ndarray:
        z, rot, _, _ = frame.at(q)
        e = 0.5 * sum(rot[:, c] @ _skew(r0[:, c]) for c in range(3))  # sum_c r_c x r0_c
        return np.concatenate([[z - z0], e])

    def jacobian(q: np.ndarray) -> np.ndarray:
        _, rot, jp, jr = frame.at(q)
        de = np.zeros((arm.dim, 3))
        for c in range(3):
            dr = jr.T @ _skew(rot[:, c])  # (7, 3): d r_c / dq_j = w_j x r_c
            de += 0.5 * (dr @ _skew(r0[:, c]))
        return np.vstack([jp[2:3], de.T])

    return AnalyticConstraint(
        function, arm.dim, 4, jacobian, tolerance, name="wipe: tool flat on the plane"
    )


def constraint_for(arm: Arm, task: ArmTask, tolerance: float = TOLERANCE) -> AnalyticConstraint:
    """The analytic constraint of a task ("upright": carry's, "flat": wipe's).

    Raises:
        RobotError: a task with another kind of constraint.
    """
    if task.constraint == "upright":
        return carry_constraint(arm, tolerance)
    if task.constraint == "flat":
        return wipe_constraint(arm, task, tolerance)
    raise RobotError(f"task {task.name!r} has no analytic constraint ({task.constraint!r})")


__all__ = ["TOLERANCE", "carry_constraint", "wipe_constraint", "constraint_for"]
