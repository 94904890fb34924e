"""Damped-least-squares IK of the arm's tool site on MuJoCo's site Jacobian, with the one
redundant degree of freedom resolved toward a rest posture."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..exceptions import InvalidConfigurationError, RobotError
from .robot import Arm


@dataclass(frozen=True)
class IKConfig:
    """Settings of :class:`ToolIK`.

    Attributes:
        damping: lambda^2 of the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1 [m^2].
        tol: convergence: position error [m] and rotation error [rad] both below this, and the
            null-space step below it [rad].
        max_iter: iteration cap.
        null_gain: fraction of the null-space step toward the rest posture per iteration, in
            (0, 1]; with the rest term converged, the solution is the configuration nearest the
            rest posture (in the Euclidean joint metric) among those reaching the target, so a
            smooth target path gives a smooth joint path.
        max_step: largest joint change per iteration [rad] (a longer step is scaled down), so
            that a far target is approached, not overshot.
    """

    damping: float = 1e-8
    tol: float = 1e-10
    max_iter: int = 500
    null_gain: float = 1.0
    max_step: float = 0.2

    def __post_init__(self) -> None:
        for name in ("damping", "tol", "max_step"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise InvalidConfigurationError(f"{name} must be a finite number > 0; got {v!r}")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int):
            raise InvalidConfigurationError(f"max_iter must be an integer; got {self.max_iter!r}")
        if self.max_iter < 1:
            raise InvalidConfigurationError(f"max_iter must be >= 1; got {self.max_iter}")
        if not 0 < self.null_gain <= 1:
            raise InvalidConfigurationError(f"null_gain must be in (0, 1]; got {self.null_gain!r}")


def rotation_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(3,) rotation vector w with exp([w]) r = r_target, world frame [rad]."""
    e = r_target @ r.T
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, e.ravel())
    w = np.empty(3)
    mujoco.mju_quat2Vel(w, quat, 1.0)
    return w


class ToolIK:
    """Place the tool site at a position and orientation (6 constraints on 7 joints).

    Each iteration solves the damped least-squares step dq = J^+ e for the pose error
    e = (dp, w) with J from ``mj_jacSite``, plus the projection (I - pinv(J) J) of a step toward
    ``rest`` onto J's null space.

    Args:
        arm: the arm.
        config: tolerances and gains.
        rest: (7,) rest posture [rad]; default the home pose.
    """

    def __init__(self, arm: Arm, config: IKConfig | None = None, rest=None) -> None:
        self.arm, self.config = arm, config or IKConfig()
        self.rest = arm.home.copy() if rest is None else arm.check(rest, "rest").copy()
        self._data = mujoco.MjData(arm.model)
        self._jp = np.zeros((3, arm.model.nv))
        self._jr = np.zeros((3, arm.model.nv))

    def solve(self, position, rotation, q0) -> np.ndarray:
        """The configuration nearest the rest posture that puts the tool at the target.

        Args:
            position: (3,) target tool-site position, world frame [m].
            rotation: (3, 3) target tool-site orientation (a rotation matrix).
            q0: (7,) initial guess [rad] (the previous point of a path).

        Returns:
            (7,) joint angles within the limits [rad].

        Raises:
            RobotError: no convergence in ``max_iter`` iterations (out of reach), or the
                solution needs a joint outside its limits.
        """
        arm, cfg, m, d = self.arm, self.config, self.arm.model, self._data
        p_t = np.asarray(position, dtype=float)
        r_t = np.asarray(rotation, dtype=float)
        if p_t.shape != (3,) or r_t.shape != (3, 3):
            raise InvalidConfigurationError(
                f"position must be (3,) and rotation (3, 3); got {p_t.shape}, {r_t.shape}"
            )
        q = np.array(q0, dtype=float)
        dofs, s = arm.dof_index, arm.tool_site
        err = np.inf
        for _ in range(cfg.max_iter):
            d.qpos[arm.qpos_index] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, self._jp, self._jr, s)
            jac = np.vstack([self._jp[:, dofs], self._jr[:, dofs]])  # (6, 7)
            e = np.concatenate(
                [p_t - d.site_xpos[s], rotation_error(r_t, d.site_xmat[s].reshape(3, 3))]
            )
            pinv = jac.T @ np.linalg.inv(jac @ jac.T + cfg.damping * np.eye(6))  # (7, 6)
            # the exact null-space projector (a damped one would leave a residual ~ damping)
            null = (np.eye(arm.dim) - np.linalg.pinv(jac) @ jac) @ (self.rest - q)
            err = max(float(np.abs(e).max()), float(np.abs(null).max()))
            if err < cfg.tol:
                break
            dq = pinv @ e + cfg.null_gain * null
            q = q + dq * min(1.0, cfg.max_step / float(np.abs(dq).max()))
        else:
            raise RobotError(
                f"tool IK did not converge for the target {p_t.tolist()} (error {err:.2e})"
            )
        bad = arm.violations(q[None])[0]
        if bad:
            raise RobotError(f"tool IK for the target {p_t.tolist()} needs {bad}")
        return q


__all__ = ["IKConfig", "ToolIK", "rotation_error"]
