"""The KHR-2HV humanoid: its MuJoCo model, joints, limits, planning joints, poses and placement."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .exceptions import InvalidConfigurationError

ASSETS = Path(__file__).parent / "assets" / "khr2hv"
PLANNING_JOINTS = (
    "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
    "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",
)  # fmt: skip


def leg_pose(
    hip_flex: float,
    knee_flex: float,
    hip_roll: float = 0.0,
    side: str = "l",
    ankle_extra: float = 0.0,
) -> list[float]:
    """One leg's 5 joint values from anatomical angles, with the foot kept parallel to the torso.

    The model keeps the Webots axes, whose pitch signs mirror between legs: for the left leg
    hip flexion is +, knee flexion -, and the foot stays flat when ankle = hip + knee; the right
    leg has the opposite pitch signs. A foot stays flat in roll when ankle roll = -hip roll.

    Args:
        hip_flex: hip flexion (thigh forward) [rad].
        knee_flex: knee flexion (>= 0) [rad].
        hip_roll: hip roll (Webots axis -x, + tilts the leg toward -y) [rad].
        side: "l" or "r".
        ankle_extra: extra ankle pitch beyond flat (+ toes up, anatomically) [rad].

    Returns:
        [hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll].
    """
    s = 1.0 if side == "l" else -1.0
    hip, knee = s * hip_flex, -s * knee_flex
    return [hip_roll, hip, knee, hip + knee + s * ankle_extra, -hip_roll]


@dataclass(frozen=True)
class PlacementResult:
    """A configuration placed on a stance foot.

    Attributes:
        qpos: (nq,) full MuJoCo position, free joint included.
        stance: "l" or "r", the foot put flat on the floor.
        other_sole_z: height of the other sole's centre above the floor [m].
        support: "double" when the other sole is within 2 mm of the floor, else the stance side.
    """

    qpos: np.ndarray
    stance: str
    other_sole_z: float
    support: str


class Humanoid:
    """The KHR-2HV in its scene, with the facts a planner and an evaluator need.

    Attributes:
        model: the compiled ``MjModel`` of ``scene.xml`` (robot, floor, sensors).
        joint_names: the 17 actuated joints in qpos[7:] order (= actuator order).
        lower, upper: (17,) joint limits [rad].
        planning_joints: the 10 leg joints that are planned, in planning order.
        planning_index: (10,) their indices into the 17 actuated joints.
        stand: (10,) the standing pose (a slight crouch) in planning coordinates [rad].
    """

    def __init__(self, scene: Path | str = ASSETS / "scene.xml") -> None:
        self.model = mujoco.MjModel.from_xml_path(str(scene))
        m = self.model
        self.joint_names = tuple(m.joint(i).name for i in range(1, m.njnt))
        if tuple(m.actuator(i).name for i in range(m.nu)) != self.joint_names:
            raise InvalidConfigurationError("actuator order must equal the qpos order of joints")
        self.lower = m.jnt_range[1:, 0].copy()
        self.upper = m.jnt_range[1:, 1].copy()
        self.planning_joints = PLANNING_JOINTS
        self.planning_index = np.array([self.joint_names.index(j) for j in PLANNING_JOINTS])
        # a slight crouch with the legs abducted 0.06 rad: the published soles are only 5 mm
        # apart at q = 0, so any weight shift would bring them together
        self.stand = np.array(leg_pose(0.35, 0.7, -0.06, "l") + leg_pose(0.35, 0.7, 0.06, "r"))
        self._data = mujoco.MjData(m)
        self._sole = {s: m.site(f"{s}_sole").id for s in "lr"}

    @property
    def planning_lower(self) -> np.ndarray:
        """(10,) lower limits of the planning joints [rad]."""
        return self.lower[self.planning_index]

    @property
    def planning_upper(self) -> np.ndarray:
        """(10,) upper limits of the planning joints [rad]."""
        return self.upper[self.planning_index]

    def full(self, q: np.ndarray) -> np.ndarray:
        """Planning coordinates (..., 10) -> all 17 actuated joints (arms and head at 0)."""
        q = np.asarray(q, dtype=float)
        out = np.zeros(q.shape[:-1] + (len(self.joint_names),))
        out[..., self.planning_index] = q
        return out

    def check(self, q, name: str = "q") -> np.ndarray:
        """Validate planning configurations: (B, 10) or (10,), finite, within joint limits.

        Raises:
            InvalidConfigurationError: naming the bad shape, the NaN, or the joint and value
                outside its limits.
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (10,) or q.ndim not in (1, 2):
            raise InvalidConfigurationError(
                f"{name} must have shape (10,) or (B, 10); got {q.shape}"
            )
        bad = self.violations(q.reshape(-1, 10))
        for i, msg in enumerate(bad):
            if msg:
                raise InvalidConfigurationError(
                    f"{name}[{i}]: {msg}" if q.ndim == 2 else f"{name}: {msg}"
                )
        return q

    def violations(self, q: np.ndarray) -> list[str]:
        """Per row of (B, 10) planning or (B, 17) full configurations: "" if fine, else what
        is wrong (NaN, or the first joint outside its limits)."""
        if q.shape[-1] == 10:
            names, lo, hi = self.planning_joints, self.planning_lower, self.planning_upper
        else:
            names, lo, hi = self.joint_names, self.lower, self.upper
        out = []
        for row in q:
            if not np.isfinite(row).all():
                j = int(np.flatnonzero(~np.isfinite(row))[0])
                out.append(f"{names[j]} is not finite ({row[j]})")
                continue
            off = np.flatnonzero((row < lo - 1e-9) | (row > hi + 1e-9))
            if len(off):
                j = int(off[0])
                out.append(
                    f"joint {names[j]}={row[j]:.4f} rad is outside its limits "
                    f"[{lo[j]:.4f}, {hi[j]:.4f}]"
                )
            else:
                out.append("")
        return out

    def place_on_foot(
        self, q: np.ndarray, stance: str = "auto", heading: float = 0.0
    ) -> PlacementResult:
        """Put the body so that the stance sole is flat on the floor at (0, 0) [m].

        Args:
            q: (10,) planning configuration.
            stance: "l", "r", or "auto" (the foot that leaves the other sole not below the
                floor; the left one when both do).
            heading: yaw of the torso [rad].

        Returns:
            A :class:`PlacementResult`.
        """
        q = self.check(q)
        if stance == "auto":
            left = self.place_on_foot(q, "l", heading)
            return left if left.other_sole_z >= -1e-3 else self.place_on_foot(q, "r", heading)
        if stance not in ("l", "r"):
            raise InvalidConfigurationError(f"stance must be 'l', 'r' or 'auto'; got {stance!r}")
        m, d = self.model, self._data
        d.qpos[:] = 0
        d.qpos[3] = 1
        d.qpos[7:] = self.full(q)
        mujoco.mj_kinematics(m, d)
        sid = self._sole[stance]
        p_s, r_s = d.site_xpos[sid].copy(), d.site_xmat[sid].reshape(3, 3).copy()
        psi = heading + np.arctan2(r_s[1, 0], r_s[0, 0])
        c, s = np.cos(psi), np.sin(psi)
        r_des = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        r_t = r_des @ r_s.T
        p_t = -r_t @ p_s
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, r_t.ravel())
        d.qpos[:3], d.qpos[3:7] = p_t, quat
        mujoco.mj_kinematics(m, d)
        other = "r" if stance == "l" else "l"
        z = float(d.site_xpos[self._sole[other]][2])
        support = "double" if abs(z) < 2e-3 else stance
        return PlacementResult(d.qpos.copy(), stance, z, support)


def load() -> Humanoid:
    """The KHR-2HV humanoid in its scene (floor, light, foot-floor contact sensors)."""
    return Humanoid()
