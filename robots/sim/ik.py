"""Leg inverse kinematics: sole positions in the root-body frame with both feet parallel to it."""

from __future__ import annotations

import mujoco
import numpy as np

from ..exceptions import RobotError
from .model import Robot
from .support import SIDES


class LegIK:
    """Damped least squares on MuJoCo's site Jacobians, root-body frame, feet kept flat.

    Args:
        robot: the robot.
        damping: Levenberg damping of the normal equations.
        tol: position (m) and orientation (rad) tolerance.
        max_iter: iteration cap.
    """

    def __init__(
        self, robot: Robot, damping: float = 1e-6, tol: float = 1e-9, max_iter: int = 100
    ) -> None:
        self.robot = robot
        self.damping, self.tol, self.max_iter = damping, tol, max_iter
        self._data = mujoco.MjData(robot.model)
        self._sites = [robot.sites[s] for s in SIDES]
        self._dofs = robot.dof_index[robot.planning_index]  # qvel columns of the planning joints

    def sole_positions(self, q: np.ndarray) -> np.ndarray:
        """(dim,) planning configuration -> (2, 3) left and right sole centres, root frame [m]."""
        d = self._data
        d.qpos[:] = self.robot.qpos(self.robot.full(q))
        mujoco.mj_kinematics(self.robot.model, d)
        return np.stack([d.site_xpos[s].copy() for s in self._sites])

    def solve(self, targets: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """Planning configuration putting the soles at ``targets`` (2, 3), soles flat.

        Raises:
            RobotError: when the targets are out of reach (no convergence) or need a joint
                outside its limits.
        """
        m, d, r = self.robot.model, self._data, self.robot
        q = np.array(q0, dtype=float)
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for _ in range(self.max_iter):
            d.qpos[:] = r.qpos(r.full(q))
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            errs, jacs = [], []
            for k, s in enumerate(self._sites):
                mujoco.mj_jacSite(m, d, jp, jr, s)
                rot = d.site_xmat[s].reshape(3, 3)
                # orientation error: rotation taking the sole frame to the root frame
                w = 0.5 * np.array(
                    [rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]]
                )
                errs += [targets[k] - d.site_xpos[s], -w]
                jacs += [jp[:, self._dofs], jr[:, self._dofs]]
            e, jac = np.concatenate(errs), np.concatenate(jacs)
            if np.abs(e).max() < self.tol:
                break
            q = q + np.linalg.solve(jac.T @ jac + self.damping * np.eye(r.dim), jac.T @ e)
        else:
            raise RobotError(
                f"leg IK did not converge for sole targets {targets.tolist()} "
                f"(error {np.abs(e).max():.2e})"
            )
        bad = r.violations(q[None])[0]
        if bad:
            raise RobotError(f"leg IK for sole targets {targets.tolist()} needs {bad}")
        return q
