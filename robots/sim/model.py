"""A robot model handle: any MJCF, with a floating base (its feet, sensors and standing
keyframe) or fixed (its joints and rest keyframe only), and its actuated and planning joints.
Every robot fact (dimensions, limits, state offsets, sole sizes, servo gains, the standing pose)
is read from the compiled ``MjModel``; the :class:`RobotSpec` only names things in the MJCF."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..exceptions import InvalidConfigurationError
from .support import SUPPORT, BySide, Support, SupportThresholds

# "auto" placement takes the first foot that leaves the other sole above -1 mm [m]
PENETRATION_TOL = 1e-3


@dataclass(frozen=True)
class FootSpec:
    """The MJCF names of one foot.

    Attributes:
        site: site at the sole's centre, z along the sole's normal (placement and kinematics).
        geom: the sole's box geom; its x and y half-sizes are the support rectangle.
        touch: touch sensor of the sole [N].
        floor_contact: contact sensor between the sole geom and the floor (``data="found"``
            first).
    """

    site: str
    geom: str
    touch: str
    floor_contact: str


FLOATING_FIELDS = ("left", "right", "root_body", "gyro", "up_axis", "self_contact", "robot_floor")
"""The :class:`RobotSpec` fields a floating-base robot needs and a fixed-base robot lacks."""


@dataclass(frozen=True)
class RobotSpec:
    """What :class:`Robot` needs to know of an MJCF beyond the model itself: names only, and the
    one servo fact a linear position actuator cannot hold.

    A floating-base robot (balance judged by the rollout) names every field. A fixed-base robot
    (bolted to its table) names only ``scene``, ``planning_joints``, ``max_speed`` and its rest
    keyframe ``stand_key``: no feet, no IMU, no floor sensors (``root_body`` None).

    Attributes:
        scene: the MJCF file to load (the robot in its scene, floor and floor sensors included).
        planning_joints: the actuated joints that are planned, in planning order.
        left, right: the feet (floating base only).
        root_body: the floating-base body (its free joint places the robot); None: fixed base.
        gyro: gyroscope sensor on the root body [rad/s] (floating base only).
        up_axis: ``framezaxis`` sensor of the root body (tilt) (floating base only).
        self_contact: contact sensor of the robot with itself (``data="found"``) (floating
            base only).
        robot_floor: contact sensor of the robot's subtree with the floor (``data="found"``)
            (floating base only).
        max_speed: the servos' velocity clamp [rad/s] (emulated by the rollout's targets).
        stand_key: name of the standing (fixed base: rest) keyframe in the MJCF.
    """

    scene: Path | str
    planning_joints: tuple[str, ...]
    left: FootSpec | None = None
    right: FootSpec | None = None
    root_body: str | None = None
    gyro: str | None = None
    up_axis: str | None = None
    self_contact: str | None = None
    robot_floor: str | None = None
    max_speed: float | None = None
    stand_key: str = "stand"

    def __post_init__(self) -> None:
        if self.max_speed is None:
            raise InvalidConfigurationError("a RobotSpec needs max_speed [rad/s]")
        given = [f for f in FLOATING_FIELDS if getattr(self, f) is not None]
        if self.root_body is None and given:
            raise InvalidConfigurationError(
                f"a fixed-base RobotSpec (root_body None) has no {given}: those are a floating "
                "base's feet and sensors"
            )
        missing = [f for f in FLOATING_FIELDS if getattr(self, f) is None]
        if self.root_body is not None and missing:
            raise InvalidConfigurationError(f"a floating-base RobotSpec needs {missing}")

    @property
    def fixed_base(self) -> bool:
        """True when the robot has no floating base (no feet, no IMU)."""
        return self.root_body is None


@dataclass(frozen=True)
class PlacementResult:
    """A configuration placed on a stance foot.

    Attributes:
        qpos: (nq,) full MuJoCo position, free joint included.
        stance: the foot put flat on the floor (``Support.LEFT`` or ``Support.RIGHT``).
        other_sole_z: height of the other sole's centre above the floor [m].
        support: ``Support.DOUBLE`` when every corner of the other sole is within
            ``SupportThresholds.height`` of the floor, else the stance side.
    """

    qpos: np.ndarray
    stance: Support
    other_sole_z: float
    support: Support


def _named(model: mujoco.MjModel, kind: str, name: str) -> int:
    try:
        return getattr(model, kind)(name).id
    except KeyError:
        raise InvalidConfigurationError(f"the model has no {kind} named {name!r}") from None


class Robot:
    """A robot in its MuJoCo scene, with the facts a planner and an evaluator need. A
    fixed-base robot (``spec.fixed_base``) has no root, feet or soles: ``root_body``,
    ``root_qpos``, ``root_dof``, ``sites`` and ``sole_half`` are None and
    :meth:`place_on_foot` refuses it.

    Attributes:
        spec: the names it was built from.
        model: the compiled ``MjModel`` of ``spec.scene``.
        scene: path of the loaded MJCF (kinematics parses this same file).
        joint_names: the actuated joints, in actuator order (= qpos order).
        qpos_index, dof_index: (nu,) their qpos and qvel addresses.
        root_qpos, root_dof: qpos (7) and qvel (6) addresses of the free joint.
        lower, upper: (nu,) joint limits [rad].
        planning_joints: the planned joints, in planning order.
        planning_index: (dim,) their indices into ``joint_names``.
        dim: number of planning joints.
        stand: (dim,) the standing keyframe ``spec.stand_key`` in planning coordinates [rad].
        stand_qpos: (nq,) that keyframe's full position.
        sole_half: {side: (2,) half length (x) and half width (y) of the sole} [m].
        servo_gain: (nu,) P = kp / kv of the position actuators [1/s].
        max_speed: the servos' velocity clamp [rad/s].
        support: the thresholds that decide support.
    """

    def __init__(self, spec: RobotSpec, support: SupportThresholds = SUPPORT) -> None:
        self.spec, self.scene, self.support = spec, Path(spec.scene), support
        self.model = mujoco.MjModel.from_xml_path(str(self.scene))
        m = self.model
        if m.nu == 0 or not (m.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT).all():
            raise InvalidConfigurationError("every actuator must drive a joint")
        jids = m.actuator_trnid[:, 0]
        self.joint_names = tuple(m.joint(int(j)).name for j in jids)
        self.qpos_index = m.jnt_qposadr[jids].copy()
        self.dof_index = m.jnt_dofadr[jids].copy()
        if (np.diff(self.qpos_index) <= 0).any():
            raise InvalidConfigurationError("actuator order must equal the qpos order of joints")
        self.root_body = self.root_qpos = self.root_dof = None
        if not spec.fixed_base:
            root = _named(m, "body", spec.root_body)
            jroot = m.body_jntadr[root]
            if jroot < 0 or m.jnt_type[jroot] != mujoco.mjtJoint.mjJNT_FREE:
                raise InvalidConfigurationError(f"body {spec.root_body!r} has no free joint")
            self.root_body = root
            self.root_qpos = int(m.jnt_qposadr[jroot])
            self.root_dof = int(m.jnt_dofadr[jroot])
        self.lower = m.jnt_range[jids, 0].copy()
        self.upper = m.jnt_range[jids, 1].copy()
        self.planning_joints = tuple(spec.planning_joints)
        missing = [j for j in self.planning_joints if j not in self.joint_names]
        if missing or len(set(self.planning_joints)) != len(self.planning_joints):
            raise InvalidConfigurationError(
                f"planning joints must be distinct actuated joints; not actuated: {missing}"
            )
        self.planning_index = np.array([self.joint_names.index(j) for j in self.planning_joints])
        self.dim = len(self.planning_joints)
        key = _named(m, "key", spec.stand_key)
        self.stand_qpos = m.key_qpos[key].copy()
        self.stand = self.stand_qpos[self.qpos_index[self.planning_index]].copy()
        self.sites = self.sole_half = None
        if not spec.fixed_base:
            feet = {Support.LEFT: spec.left, Support.RIGHT: spec.right}
            self.sites = BySide({s: _named(m, "site", f.site) for s, f in feet.items()})
            self.sole_half = BySide(
                {s: m.geom_size[_named(m, "geom", f.geom), :2].copy() for s, f in feet.items()}
            )
        kp, kv = m.actuator_gainprm[:, 0], -m.actuator_biasprm[:, 2]
        self.servo_gain = np.where(kv > 0, kp / np.where(kv > 0, kv, 1), np.inf)
        self.max_speed = float(spec.max_speed)
        self._data = mujoco.MjData(m)

    @property
    def planning_lower(self) -> np.ndarray:
        """(dim,) lower limits of the planning joints [rad]."""
        return self.lower[self.planning_index]

    @property
    def planning_upper(self) -> np.ndarray:
        """(dim,) upper limits of the planning joints [rad]."""
        return self.upper[self.planning_index]

    def full(self, q: np.ndarray) -> np.ndarray:
        """Planning coordinates (..., dim) -> all actuated joints (the others at 0)."""
        q = np.asarray(q, dtype=float)
        out = np.zeros(q.shape[:-1] + (len(self.joint_names),))
        out[..., self.planning_index] = q
        return out

    @property
    def fixed_base(self) -> bool:
        """True for a robot without a floating base (no feet, no IMU)."""
        return self.spec.fixed_base

    def qpos(self, full: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """(nu,) actuated joints -> (nq,) position, the free joint at ``base`` (7) or the
        identity at the origin (a fixed-base robot: ``base`` must be None)."""
        out = np.zeros(self.model.nq)
        r = self.root_qpos
        if r is None:
            if base is not None:
                raise InvalidConfigurationError("a fixed-base robot has no base to place")
        else:
            out[r : r + 7] = (0, 0, 0, 1, 0, 0, 0) if base is None else base
        out[self.qpos_index] = full
        return out

    def check(self, q, name: str = "q") -> np.ndarray:
        """Validate planning configurations: (B, dim) or (dim,), finite, within joint limits.

        Raises:
            InvalidConfigurationError: naming the bad shape, the NaN, or the joint and value
                outside its limits.
        """
        q = np.asarray(q, dtype=float)
        n = self.dim
        if q.shape[-1:] != (n,) or q.ndim not in (1, 2):
            raise InvalidConfigurationError(
                f"{name} must have shape ({n},) or (B, {n}); got {q.shape}"
            )
        bad = self.violations(q.reshape(-1, n))
        for i, msg in enumerate(bad):
            if msg:
                raise InvalidConfigurationError(
                    f"{name}[{i}]: {msg}" if q.ndim == 2 else f"{name}: {msg}"
                )
        return q

    def violations(self, q: np.ndarray) -> list[str]:
        """Per row of (B, dim) planning or (B, nu) full configurations: "" if fine, else what
        is wrong (NaN, or the first joint outside its limits)."""
        if q.shape[-1] == self.dim:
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

    def sole_corner_heights(self, data: mujoco.MjData, side) -> np.ndarray:
        """(4,) heights of a sole's rectangle corners above the floor, from ``data``'s
        kinematics [m]."""
        if self.fixed_base:
            raise InvalidConfigurationError("a fixed-base robot has no soles")
        s = Support.side(side)
        sid = self.sites[s]
        hx, hy = self.sole_half[s]
        r = data.site_xmat[sid].reshape(3, 3)
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return data.site_xpos[sid][2] + local @ r[2, :2]

    def place_on_foot(self, q: np.ndarray, stance="auto", heading: float = 0.0) -> PlacementResult:
        """Put the body so that the stance sole is flat on the floor at (0, 0) [m].

        Args:
            q: (dim,) planning configuration.
            stance: ``Support.LEFT``/``RIGHT`` (or "l"/"r"), or "auto" (the foot that leaves the
                other sole not below the floor; the left one when both do).
            heading: yaw of the root body [rad].

        Returns:
            A :class:`PlacementResult`.
        """
        if self.fixed_base:
            raise InvalidConfigurationError("a fixed-base robot has no feet to stand on")
        q = self.check(q)
        if stance == "auto":
            left = self.place_on_foot(q, Support.LEFT, heading)
            if left.other_sole_z >= -PENETRATION_TOL:
                return left
            return self.place_on_foot(q, Support.RIGHT, heading)
        if stance not in ("l", "r", "left", "right"):  # Support members compare as their value
            raise InvalidConfigurationError(
                f"stance must be 'left'/'l', 'right'/'r' or 'auto'; got {stance!r}"
            )
        stance = Support.side(stance)
        m, d, r = self.model, self._data, self.root_qpos
        d.qpos[:] = self.qpos(self.full(q))
        mujoco.mj_kinematics(m, d)
        sid = self.sites[stance]
        p_s, r_s = d.site_xpos[sid].copy(), d.site_xmat[sid].reshape(3, 3).copy()
        psi = heading + np.arctan2(r_s[1, 0], r_s[0, 0])
        c, s = np.cos(psi), np.sin(psi)
        r_des = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        r_t = r_des @ r_s.T
        p_t = -r_t @ p_s
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, r_t.ravel())
        d.qpos[r : r + 3], d.qpos[r + 3 : r + 7] = p_t, quat
        mujoco.mj_kinematics(m, d)
        other = stance.other
        z = float(d.site_xpos[self.sites[other]][2])
        down = np.abs(self.sole_corner_heights(d, other)).max() < self.support.height
        return PlacementResult(d.qpos.copy(), stance, z, Support.DOUBLE if down else stance)


__all__ = [
    "FootSpec",
    "RobotSpec",
    "Robot",
    "PlacementResult",
    "PENETRATION_TOL",
    "FLOATING_FIELDS",
]
