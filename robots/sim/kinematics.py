"""Batched kinematics of a robot with pytorch-kinematics: foot poses, CoM, support margin."""

from __future__ import annotations

import numpy as np
import torch

from ..exceptions import InvalidConfigurationError
from ._pk_compat import build_chain_from_model
from .model import Robot
from .support import SIDES, BySide, Support


def _yaw_only(r: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3) rotations -> (B, 3, 3) rotations about z with the same heading."""
    psi = torch.atan2(r[:, 1, 0], r[:, 0, 0])
    c, s, z, o = psi.cos(), psi.sin(), torch.zeros_like(psi), torch.ones_like(psi)
    return torch.stack(
        [torch.stack([c, -s, z], -1), torch.stack([s, c, z], -1), torch.stack([z, z, o], -1)], -2
    )


class Kinematics:
    """Forward kinematics of a robot from the MJCF it was loaded from, in float64 torch.

    The chain is built from ``robot.model``, the ``MjModel`` the robot loaded, so a modified or
    second MJCF gets its own kinematics. Sole rectangles are the sole geoms' half-sizes in the
    model.

    Frames are expressed in the root-body frame unless a stance is given, in which case the robot
    is placed as :meth:`robots.sim.Robot.place_on_foot` places it (stance sole flat at the
    world origin, same heading), batched.

    Args:
        robot: the robot (masses and CoM offsets come from its compiled model).
        dtype: torch dtype of the chain (float64 for the 1e-6 m agreement with MuJoCo).

    Raises:
        InvalidConfigurationError: the parsed chain's joints differ from the model's actuated
            joints.
    """

    def __init__(self, robot: Robot, dtype: torch.dtype = torch.float64) -> None:
        if getattr(robot, "fixed_base", False):
            raise InvalidConfigurationError("Kinematics gives a floating base's feet and CoM; "
                                            "this robot is fixed-base")  # fmt: skip
        self.robot = robot
        root_name = robot.spec.root_body
        self.chain = build_chain_from_model(robot.model, root_name).to(dtype=dtype)
        self.dtype = dtype
        # the chain's root keeps the root body's pos as an offset: undo it
        root = self.chain.find_frame(root_name).link.offset.get_matrix()[0].to(dtype)
        self._root_inv = torch.linalg.inv(root)
        if self.chain.get_joint_parameter_names() != list(robot.joint_names):
            raise InvalidConfigurationError(
                "pytorch-kinematics joint order differs from the model's actuated joints"
            )
        m = robot.model
        ids = np.flatnonzero(m.body_rootid == robot.root_body)  # the robot's bodies
        self._body_idx = self.chain.get_frame_indices(*(m.body(int(i)).name for i in ids))
        self._mass = torch.tensor(m.body_mass[ids], dtype=dtype)
        self._ipos = torch.tensor(m.body_ipos[ids], dtype=dtype)
        sites = {Support.LEFT: robot.spec.left.site, Support.RIGHT: robot.spec.right.site}
        self._sole_idx = BySide({s: self.chain.get_frame_indices(n) for s, n in sites.items()})
        self.sole_half = robot.sole_half

    def _qfull(self, q) -> torch.Tensor:
        """(B, dim) or (B, nu), or one row: validated, as (B, nu) float tensor."""
        q = torch.as_tensor(
            np.asarray(q) if not isinstance(q, torch.Tensor) else q, dtype=self.dtype
        )
        if q.dim() == 1:
            q = q[None]
        nu = len(self.robot.joint_names)
        if q.dim() != 2 or q.shape[-1] not in (self.robot.dim, nu):
            raise InvalidConfigurationError(
                f"q must have shape (B, {self.robot.dim}) or (B, {nu}); got {tuple(q.shape)}"
            )
        bad = ~torch.isfinite(q)
        if bad.any():
            i, j = (int(v) for v in bad.nonzero()[0])
            raise InvalidConfigurationError(f"q[{i}, {j}] is not finite ({float(q[i, j])})")
        if q.shape[-1] == self.robot.dim:
            full = torch.zeros(q.shape[0], len(self.robot.joint_names), dtype=self.dtype)
            full[:, torch.as_tensor(self.robot.planning_index)] = q
            q = full
        return q

    def _frames(self, q) -> torch.Tensor:
        """(B, dim or nu) -> (F, B, 4, 4) all frames in the root frame."""
        return self._root_inv @ self.chain.forward_kinematics_tensor(self._qfull(q))

    def _base(self, t: torch.Tensor, stance) -> torch.Tensor:
        """(F, B, 4, 4) root-frame transforms -> world <- root (B, 4, 4) for a stance."""
        b = t.shape[1]
        if stance is None:
            return torch.eye(4, dtype=self.dtype).expand(b, 4, 4)
        t_sole = t[self._sole_idx[stance]][0]  # (B, 4, 4) root <- sole
        des = torch.eye(4, dtype=self.dtype).repeat(b, 1, 1)
        des[:, :3, :3] = _yaw_only(t_sole[:, :3, :3])
        return des @ torch.linalg.inv(t_sole)

    def foot_poses(self, q, stance=None) -> dict[str, torch.Tensor]:
        """Sole-centre poses.

        Args:
            q: (B, dim) planning or (B, nu) full configurations [rad].
            stance: None (root frame), or a foot side (``Support.LEFT``/``RIGHT``, "l"/"r").

        Returns:
            {Support.LEFT: (B, 4, 4), Support.RIGHT: (B, 4, 4)} homogeneous transforms (a
            :class:`BySide`, so "l" and "r" work as keys too).

        Raises:
            InvalidConfigurationError: q has the wrong shape or is not finite.
        """
        t = self._frames(q)
        return self._feet(t, self._base(t, stance))

    def com(self, q, stance=None) -> torch.Tensor:
        """Whole-body centre of mass: (B, dim or nu) -> (B, 3) [m]."""
        t = self._frames(q)
        return self._com(t, self._base(t, stance))

    def sole_corners(self, q, stance) -> dict[str, torch.Tensor]:
        """World corners of both soles' rectangles: {side: (B, 4, 3)} [m]."""
        t = self._frames(q)
        return self._corners(self._feet(t, self._base(t, stance)))

    def _feet(self, t: torch.Tensor, base: torch.Tensor) -> dict[str, torch.Tensor]:
        return BySide({s: base @ t[self._sole_idx[s]][0] for s in SIDES})

    def _com(self, t: torch.Tensor, base: torch.Tensor) -> torch.Tensor:
        tb = t[self._body_idx]  # (nbody, B, 4, 4)
        com_b = (tb[..., :3, :3] @ self._ipos[:, None, :, None])[..., 0] + tb[..., :3, 3]
        com = (self._mass[:, None, None] * com_b).sum(0) / self._mass.sum()
        return (base[:, :3, :3] @ com[..., None])[..., 0] + base[:, :3, 3]

    def _corners(self, poses: dict) -> BySide:
        out = BySide()
        for s in SIDES:
            hx, hy = (float(v) for v in self.sole_half[s])
            local = torch.tensor(
                [[hx, hy, 0, 1], [-hx, hy, 0, 1], [-hx, -hy, 0, 1], [hx, -hy, 0, 1]],
                dtype=self.dtype,
            )
            out[s] = (poses[s][:, None] @ local[None, :, :, None])[..., :3, 0]
        return out

    def support_margin(
        self, q, stance, double_tol: float | None = None
    ) -> tuple[torch.Tensor, list[Support]]:
        """Signed distance of the CoM's ground projection to the edge of the support polygon.

        The polygon is the stance sole, or the convex hull of both soles when every corner of the
        other sole is within ``double_tol`` of the floor (default ``robot.support.height``, 4 mm;
        see :mod:`robots.sim.support`). Positive inside (statically stable), negative outside.

        Args:
            q: (B, dim) planning configurations.
            stance: the stance foot (``Support.LEFT``/``RIGHT``, or "l"/"r").
            double_tol: override of the height threshold [m].

        Returns:
            margins (B,) [m] and the support used per sample (``Support.LEFT``, ``RIGHT`` or
            ``DOUBLE``).
        """
        tol = self.robot.support.height if double_tol is None else double_tol
        stance = Support.side(stance)
        t = self._frames(q)  # forward kinematics once for the soles and the CoM
        base = self._base(t, stance)
        corners = self._corners(self._feet(t, base))
        com = self._com(t, base)[:, :2].numpy()
        other = stance.other
        margins, supports = [], []
        for i in range(len(com)):
            pts = corners[stance][i, :, :2].numpy()
            z_other = float(corners[other][i, :, 2].abs().max())
            if z_other < tol:
                pts = np.concatenate([pts, corners[other][i, :, :2].numpy()])
                supports.append(Support.DOUBLE)
            else:
                supports.append(stance)
            margins.append(_polygon_margin(_convex_hull(pts), com[i]))
        return torch.tensor(margins, dtype=self.dtype), supports


def _convex_hull(p: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (monotone chain)."""
    pts = sorted(map(tuple, p))
    cross = lambda o, a, b: (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])  # noqa: E731
    lower, upper = [], []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return np.array(lower[:-1] + upper[:-1])


def _polygon_margin(hull: np.ndarray, x: np.ndarray) -> float:
    """Signed distance from x to the boundary of a CCW convex polygon (positive inside)."""
    a, b = hull, np.roll(hull, -1, axis=0)
    edge = b - a
    normal = np.stack([edge[:, 1], -edge[:, 0]], 1) / np.linalg.norm(
        edge, axis=1, keepdims=True
    )  # outward
    signed = ((x - a) * normal).sum(1)  # > 0 outside that edge
    if (signed <= 0).all():
        return float(-signed.max())
    # outside: distance to the polygon (nearest point on an edge)
    t = np.clip(((x - a) * edge).sum(1) / (edge * edge).sum(1), 0, 1)
    return -float(np.linalg.norm(a + t[:, None] * edge - x, axis=1).min())
