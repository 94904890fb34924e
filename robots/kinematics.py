"""Batched kinematics of the humanoid with pytorch-kinematics: foot poses, CoM, support margin."""

from __future__ import annotations

import numpy as np
import torch

from ._pk_compat import build_chain
from .khr2hv import ASSETS, Humanoid

SOLE_HALF = (0.050, 0.0305)  # sole plate half length (x) and half width (y) [m]


def _yaw_only(r: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3) rotations -> (B, 3, 3) rotations about z with the same heading."""
    psi = torch.atan2(r[:, 1, 0], r[:, 0, 0])
    c, s, z, o = psi.cos(), psi.sin(), torch.zeros_like(psi), torch.ones_like(psi)
    return torch.stack(
        [torch.stack([c, -s, z], -1), torch.stack([s, c, z], -1), torch.stack([z, z, o], -1)], -2
    )


class Kinematics:
    """Forward kinematics of the KHR-2HV from the same MJCF, in float64 torch.

    Frames are expressed in the torso frame unless a stance is given, in which case the robot is
    placed as :meth:`robots.khr2hv.Humanoid.place_on_foot` places it (stance sole flat at the
    world origin, same heading), batched.

    Args:
        robot: the humanoid (masses and CoM offsets come from its compiled model).
        dtype: torch dtype of the chain (float64 for the 1e-6 m agreement with MuJoCo).
    """

    def __init__(self, robot: Humanoid, dtype: torch.dtype = torch.float64) -> None:
        self.robot = robot
        xml = (ASSETS / "khr2hv.xml").read_text()
        self.chain = build_chain(xml, body="torso").to(dtype=dtype)
        self.dtype = dtype
        # the chain's root keeps the torso body's pos as an offset: undo it
        root = self.chain.find_frame("torso").link.offset.get_matrix()[0].to(dtype)
        self._root_inv = torch.linalg.inv(root)
        if self.chain.get_joint_parameter_names() != list(robot.joint_names):
            raise RuntimeError("pytorch-kinematics joint order differs from MuJoCo's qpos order")
        m = robot.model
        names = [m.body(i).name for i in range(1, m.nbody)]
        self._body_idx = self.chain.get_frame_indices(*names)
        self._mass = torch.tensor(m.body_mass[1:], dtype=dtype)
        self._ipos = torch.tensor(m.body_ipos[1:], dtype=dtype)
        self._sole_idx = {s: self.chain.get_frame_indices(f"{s}_sole") for s in "lr"}

    def _q17(self, q) -> torch.Tensor:
        q = torch.as_tensor(
            np.asarray(q) if not isinstance(q, torch.Tensor) else q, dtype=self.dtype
        )
        if q.dim() == 1:
            q = q[None]
        if q.shape[-1] == 10:
            full = torch.zeros(q.shape[0], len(self.robot.joint_names), dtype=self.dtype)
            full[:, torch.as_tensor(self.robot.planning_index)] = q
            q = full
        return q

    def _frames(self, q) -> torch.Tensor:
        """(B, 10 or 17) -> (F, B, 4, 4) all frames in the torso frame."""
        return self._root_inv @ self.chain.forward_kinematics_tensor(self._q17(q))

    def _base(self, t: torch.Tensor, stance: str | None) -> torch.Tensor:
        """(F, B, 4, 4) torso-frame transforms -> world <- torso (B, 4, 4) for a stance."""
        b = t.shape[1]
        if stance is None:
            return torch.eye(4, dtype=self.dtype).expand(b, 4, 4)
        t_sole = t[self._sole_idx[stance]][0]  # (B, 4, 4) torso <- sole
        des = torch.eye(4, dtype=self.dtype).repeat(b, 1, 1)
        des[:, :3, :3] = _yaw_only(t_sole[:, :3, :3])
        return des @ torch.linalg.inv(t_sole)

    def foot_poses(self, q, stance: str | None = None) -> dict[str, torch.Tensor]:
        """Sole-centre poses.

        Args:
            q: (B, 10) planning or (B, 17) full configurations [rad].
            stance: None (torso frame), "l" or "r" (placed on that foot).

        Returns:
            {"l": (B, 4, 4), "r": (B, 4, 4)} homogeneous transforms.
        """
        t = self._frames(q)
        return self._feet(t, self._base(t, stance))

    def com(self, q, stance: str | None = None) -> torch.Tensor:
        """Whole-body centre of mass: (B, 10 or 17) -> (B, 3) [m]."""
        t = self._frames(q)
        return self._com(t, self._base(t, stance))

    def sole_corners(self, q, stance: str) -> dict[str, torch.Tensor]:
        """World corners of both soles' rectangles: {"l": (B, 4, 3), "r": (B, 4, 3)} [m]."""
        t = self._frames(q)
        return self._corners(self._feet(t, self._base(t, stance)))

    def _feet(self, t: torch.Tensor, base: torch.Tensor) -> dict[str, torch.Tensor]:
        return {s: base @ t[self._sole_idx[s]][0] for s in "lr"}

    def _com(self, t: torch.Tensor, base: torch.Tensor) -> torch.Tensor:
        tb = t[self._body_idx]  # (nbody, B, 4, 4)
        com_b = (tb[..., :3, :3] @ self._ipos[:, None, :, None])[..., 0] + tb[..., :3, 3]
        com = (self._mass[:, None, None] * com_b).sum(0) / self._mass.sum()
        return (base[:, :3, :3] @ com[..., None])[..., 0] + base[:, :3, 3]

    def _corners(self, poses: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        hx, hy = SOLE_HALF
        local = torch.tensor(
            [[hx, hy, 0, 1], [-hx, hy, 0, 1], [-hx, -hy, 0, 1], [hx, -hy, 0, 1]], dtype=self.dtype
        )
        return {s: (poses[s][:, None] @ local[None, :, :, None])[..., :3, 0] for s in "lr"}

    def support_margin(
        self, q, stance: str, double_tol: float = 4e-3
    ) -> tuple[torch.Tensor, list[str]]:
        """Signed distance of the CoM's ground projection to the edge of the support polygon.

        The polygon is the stance sole, or the convex hull of both soles when every corner of the
        other sole is within ``double_tol`` of the floor (4 mm: recorded joints carry the servos'
        compliance, which tilts a 10 cm sole by a degree or two). Positive inside (statically
        stable), negative outside.

        Args:
            q: (B, 10) planning configurations.
            stance: "l" or "r".

        Returns:
            margins (B,) [m] and the support used per sample ("left", "right" or "double").
        """
        t = self._frames(q)  # forward kinematics once for the soles and the CoM
        base = self._base(t, stance)
        corners = self._corners(self._feet(t, base))
        com = self._com(t, base)[:, :2].numpy()
        other = "r" if stance == "l" else "l"
        margins, supports = [], []
        for i in range(len(com)):
            pts = corners[stance][i, :, :2].numpy()
            z_other = float(corners[other][i, :, 2].abs().max())
            if z_other < double_tol:
                pts = np.concatenate([pts, corners[other][i, :, :2].numpy()])
                supports.append("double")
            else:
                supports.append("left" if stance == "l" else "right")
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
