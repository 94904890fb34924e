"""The Panda-like 7-DoF arm on its table: MJCF paths, joint facts read from the model, the
modified-DH forward kinematics it was built from, and the tool pose."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ..exceptions import InvalidConfigurationError
from .joints import JOINTS

ASSETS = Path(__file__).resolve().parents[1] / "assets" / "arm"
"""The arm's asset folder (menagerie layout: arm.xml, scene.xml, README.md, LICENSE and the
generator make_arm.py)."""
MODEL_XML = ASSETS / "arm.xml"
"""The arm alone: links, joints, position actuators, the ``home`` keyframe."""
SCENE_XML = ASSETS / "scene.xml"
"""The arm on its table with the box obstacle: what :func:`load` loads."""

# arm.md's speed limits [rad/s] (the MJCF has no field for them)
MAX_SPEED = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
# arm.md's modified DH table: (a_{i-1} [m], d_i [m], alpha_{i-1} [rad]), joints 1-7, the flange
DH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
)
FLANGE = (0.0, 0.107, 0.0)
TOOL_SITE = "tool"
FLANGE_SITE = "flange"
HOME_KEY = "home"
OBSTACLE_GEOM = "obstacle"
TABLE_GEOM = "table"


def dh_transform(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """(4, 4) Craig's modified-DH link transform RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_forward(q: np.ndarray) -> np.ndarray:
    """Forward kinematics from the DH table alone (no MuJoCo), base frame = world frame.

    Args:
        q: (7,) joint angles [rad].

    Returns:
        (8, 4, 4) the frames of links 1-7 and the flange [m].
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (7,):
        raise InvalidConfigurationError(f"q must have shape (7,); got {q.shape}")
    t, out = np.eye(4), []
    for (a, d, alpha), theta in zip((*DH, FLANGE), (*q, 0.0), strict=True):
        t = t @ dh_transform(a, d, alpha, theta)
        out.append(t)
    return np.stack(out)


class Arm:
    """The arm in its scene, with the facts a planner and an evaluator need.

    Attributes:
        model: the compiled ``MjModel`` of ``scene``.
        scene: path of the loaded MJCF.
        joint_names: the actuated joints in actuator (= qpos) order; all of them are planned.
        planning_joints: the same names (the planner's D = 7 coordinates).
        dim: 7.
        lower, upper: (7,) joint limits [rad], read from the model.
        planning_lower, planning_upper: the same.
        max_speed: (7,) joint speed limits [rad/s] (arm.md).
        home: (7,) the ``home`` keyframe [rad].
        tool_site, flange_site: site ids.
        qpos_index, dof_index: (7,) qpos and qvel addresses of the joints.
    """

    def __init__(self, scene: Path | str = SCENE_XML) -> None:
        self.scene = Path(scene)
        self.model = m = mujoco.MjModel.from_xml_path(str(self.scene))
        if m.nu != len(JOINTS) or not (m.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT).all():
            raise InvalidConfigurationError(f"the arm needs {len(JOINTS)} joint actuators")
        jids = m.actuator_trnid[:, 0]
        self.joint_names = tuple(m.joint(int(j)).name for j in jids)
        if self.joint_names != JOINTS:
            raise InvalidConfigurationError(
                f"actuators must drive {list(JOINTS)} in order; got {list(self.joint_names)}"
            )
        self.planning_joints = self.joint_names
        self.dim = len(self.joint_names)
        self.qpos_index = m.jnt_qposadr[jids].copy()
        self.dof_index = m.jnt_dofadr[jids].copy()
        self.lower = m.jnt_range[jids, 0].copy()
        self.upper = m.jnt_range[jids, 1].copy()
        self.planning_lower, self.planning_upper = self.lower, self.upper
        self.max_speed = np.array(MAX_SPEED)
        try:
            self.home = m.key(HOME_KEY).qpos[self.qpos_index].copy()
            self.tool_site = m.site(TOOL_SITE).id
            self.flange_site = m.site(FLANGE_SITE).id
        except KeyError as e:
            raise InvalidConfigurationError(f"the arm model lacks {e}") from None
        self._data = mujoco.MjData(m)

    def violations(self, q: np.ndarray) -> list[str]:
        """Per row of (B, 7) configurations [rad]: "" if fine, else what is wrong (a NaN, or the
        first joint outside its limits)."""
        out = []
        for row in np.asarray(q, dtype=float):
            if not np.isfinite(row).all():
                j = int(np.flatnonzero(~np.isfinite(row))[0])
                out.append(f"{self.joint_names[j]} is not finite ({row[j]})")
                continue
            off = np.flatnonzero((row < self.lower) | (row > self.upper))
            if len(off):
                j = int(off[0])
                out.append(
                    f"joint {self.joint_names[j]}={row[j]:.4f} rad is outside its limits "
                    f"[{self.lower[j]:.4f}, {self.upper[j]:.4f}]"
                )
            else:
                out.append("")
        return out

    def check(self, q, name: str = "q") -> np.ndarray:
        """Validate configurations: (B, 7) or (7,), finite, within the joint limits.

        Raises:
            InvalidConfigurationError: naming the bad shape, the NaN, or the joint and value.
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (self.dim,) or q.ndim not in (1, 2):
            raise InvalidConfigurationError(
                f"{name} must have shape ({self.dim},) or (B, {self.dim}); got {q.shape}"
            )
        for i, msg in enumerate(self.violations(q.reshape(-1, self.dim))):
            if msg:
                raise InvalidConfigurationError(f"{name}[{i}]: {msg}" if q.ndim == 2 else msg)
        return q

    def tool_pose(self, q: np.ndarray, site: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pose of the tool site (or ``site``) in the world frame.

        Args:
            q: (T, 7) or (7,) configurations [rad].
            site: a site id; default the tool site.

        Returns:
            positions (T, 3) [m] and rotation matrices (T, 3, 3) (leading axis dropped for a
            single configuration).
        """
        q = np.asarray(q, dtype=float)
        rows = q.reshape(-1, self.dim)
        s = self.tool_site if site is None else site
        m, d = self.model, self._data
        pos, rot = np.empty((len(rows), 3)), np.empty((len(rows), 3, 3))
        for k, row in enumerate(rows):
            d.qpos[self.qpos_index] = row
            mujoco.mj_kinematics(m, d)
            pos[k], rot[k] = d.site_xpos[s], d.site_xmat[s].reshape(3, 3)
        if q.ndim == 1:
            return pos[0], rot[0]
        return pos, rot


def load(scene: Path | str = SCENE_XML) -> Arm:
    """The arm on its table with the obstacle."""
    return Arm(scene)


__all__ = [
    "ASSETS",
    "MODEL_XML",
    "SCENE_XML",
    "JOINTS",
    "MAX_SPEED",
    "DH",
    "FLANGE",
    "dh_transform",
    "dh_forward",
    "Arm",
    "load",
]
