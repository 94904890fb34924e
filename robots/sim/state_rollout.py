"""Stateful segments: one expansion runs from a stored MuJoCo state, with no re-placement and
no settling, and returns the state it reached (the evaluator of :mod:`planners.state_tree`).

A state is the float64 vector of ``mj_getState(..., mjSTATE_INTEGRATION)``: time, qpos, qvel,
act, the solver's warm start, ctrl, applied forces, mocap and equality flags: everything the
next ``mj_step`` reads. Restoring it with ``mj_setState`` and stepping gives the very bits one
continuous simulation gives, so a path of segments replays exactly (:meth:`replay`).

A segment toward a configuration target q* lasts ``segment_time``. Its servo command is the
one that brings a first-order P servo (gain P = kp / kv, ``Robot.servo_gain``) from the
segment's start q0 to q* in that time: ``c = q0 + (q* - q0) / (1 - exp(-P T))``, held over the
segment and passed through the servos' emulated velocity clamp (:func:`servo_targets`).
Joints outside the planning set are commanded to 0. The segment is judged at every step by
the thresholds of :class:`RolloutConfig` (fall, ground contact other than the feet,
self-collision, tilt, gyro, support lost); "did not settle" is no criterion (motion may go on
into the next segment). An airborne run is counted within a segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..exceptions import InvalidConfigurationError
from .model import Robot
from .rollout import RolloutConfig
from .servo import servo_targets
from .support import Support

INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True)
class StateRolloutConfig:
    """Segment timing and the thresholds that judge it.

    Attributes:
        segment_time: duration of one expansion [s] (0.04 s: eight 5 ms steps; the kick's
            0.52 s demonstration is 13 of them).
        thresholds: the rollout thresholds (``motion_time``, ``settle_time``, ``ramp`` unused;
            ``settle_speed``/``settle_gyro`` are used only by :meth:`StatefulRollout.hold`).
        vertex_tilt_deg: a segment whose end state (a tree vertex) tilts more than this is
            invalid ("tilt at the vertex") [deg], or None. A vertex is not a rest state: its
            momentum carries into the next segment or the hold, and a vertex tilted 13-19 deg
            (under the rollout's 20 deg limit) tipped past it in every hold measured on the
            kick; the demonstrations stay under 3 deg.
        capture_margin: a segment whose end state's capture point (the CoM moved on by its
            velocity times sqrt(z / g), z the CoM height: where the robot must step to stop)
            lies outside the support polygon of the soles in contact, shrunk by this margin
            [m], is invalid ("capture point outside support"); None: no such check. A vertex
            is a moving state, and this is the standard test of whether it can still stop on
            its current support: on the kick, arrivals with an upright root body (2-5 deg) but
            the CoM moving off the stance foot tipped over in every hold.
        hold_time: time a goal check holds the reached configuration to see the robot come to
            rest [s] (the 0.5 s hold of a quasi-static execution, :class:`ExecutionConfig`).
    """

    segment_time: float = 0.04
    thresholds: RolloutConfig = RolloutConfig(nthread=1)
    hold_time: float = 0.5
    vertex_tilt_deg: float | None = None
    capture_margin: float | None = 0.0

    def __post_init__(self) -> None:
        for name in ("segment_time", "hold_time", "vertex_tilt_deg", "capture_margin"):
            v = getattr(self, name)
            if v is None and name in ("vertex_tilt_deg", "capture_margin"):
                continue
            if name == "capture_margin" and isinstance(v, int | float) and v == 0:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidConfigurationError(f"{name} must be a finite number > 0; got {v!r}")
            if v <= 0:
                raise InvalidConfigurationError(f"{name} must be a finite number > 0; got {v!r}")
        if not isinstance(self.thresholds, RolloutConfig):
            raise InvalidConfigurationError(
                f"thresholds must be a RolloutConfig; got {self.thresholds!r}"
            )


@dataclass(frozen=True)
class SegmentExpansion:
    """One segment (the :class:`planners.state_tree.Expansion` contract).

    Attributes:
        valid: passed every threshold.
        state: (nstate,) the state at the segment's end (None for a rejected target).
        reason: "ok" or the first failed threshold.
        segment: (n, nu) the servo commands of each step [rad].
        support: the support phase at the end.
        max_tilt_deg: the largest tilt over the segment [deg].
    """

    valid: bool
    state: np.ndarray | None
    reason: str
    segment: np.ndarray | None
    support: Support = Support.NONE
    max_tilt_deg: float = float("nan")


class StatefulRollout:
    """Simulate segments from stored states (see the module docstring).

    Args:
        robot: the robot.
        config: segment time and thresholds.

    Raises:
        InvalidConfigurationError: a segment shorter than one timestep.
    """

    def __init__(self, robot: Robot, config: StateRolloutConfig | None = None) -> None:
        self.robot = robot
        self.config = cfg = config or StateRolloutConfig()
        m = robot.model
        self._dt = float(m.opt.timestep)
        self.n_steps = int(round(cfg.segment_time / self._dt))
        if self.n_steps < 1:
            raise InvalidConfigurationError(
                f"segment_time={cfg.segment_time} s is less than one timestep ({self._dt} s)"
            )
        self.segment_time = self.n_steps * self._dt
        self._n_hold = max(1, int(round(cfg.hold_time / self._dt)))
        self._settle_steps = max(1, int(round(self.SETTLE_WINDOW_S / self._dt)))
        self.nstate = mujoco.mj_stateSize(m, INTEGRATION)
        self._data = mujoco.MjData(m)
        self._scratch = mujoco.MjData(m)
        nq = m.nq
        self._q = 1 + robot.qpos_index[robot.planning_index]  # time is entry 0
        self._v = 1 + nq + robot.dof_index[robot.planning_index]
        self._vall = 1 + nq + robot.dof_index
        self._z = 1 + robot.root_qpos + 2
        self._gain = robot.servo_gain
        self._lead = 1.0 / (1.0 - np.exp(-np.minimum(self._gain, 1e9) * self.segment_time))
        sp = robot.spec
        names = {
            "gyro": sp.gyro, "up": sp.up_axis, "l_touch": sp.left.touch, "r_touch": sp.right.touch,
            "self_contact": sp.self_contact, "l_floor": sp.left.floor_contact,
            "r_floor": sp.right.floor_contact, "robot_floor": sp.robot_floor,
        }  # fmt: skip
        self._s = {}
        for k, name in names.items():
            try:
                sn = m.sensor(name)
            except KeyError:
                raise InvalidConfigurationError(f"the model has no sensor named {name!r}") from None
            self._s[k] = slice(int(sn.adr[0]), int(sn.adr[0] + sn.dim[0]))
        self.calls = 0

    # -- states ------------------------------------------------------------------------------
    def root_state(self, q=None) -> np.ndarray:
        """(nstate,) the robot at rest, placed on its lower foot at q (default: standing), the
        servos commanded to q: how the demonstrations start (``robots.demonstrations.record``).
        """
        r = self.robot
        q = r.stand if q is None else r.check(np.asarray(q, dtype=float), "q")
        d = self._data
        mujoco.mj_resetData(r.model, d)
        d.qpos[:] = r.place_on_foot(q).qpos
        d.ctrl[:] = r.full(q)
        mujoco.mj_forward(r.model, d)
        return self._get(d)

    def _get(self, d: mujoco.MjData) -> np.ndarray:
        out = np.empty(self.nstate)
        mujoco.mj_getState(self.robot.model, d, out, INTEGRATION)
        return out

    def check_state(self, state) -> np.ndarray:
        """A finite (nstate,) float64 state, or a clear error."""
        st = np.asarray(state, dtype=np.float64)
        if st.shape != (self.nstate,) or not np.isfinite(st).all():
            raise InvalidConfigurationError(
                f"a state must be a finite ({self.nstate},) mjSTATE_INTEGRATION vector; got "
                f"shape {st.shape}"
            )
        return st

    def configuration(self, state) -> np.ndarray:
        """(dim,) the planning joints of a state [rad]."""
        return np.asarray(state)[self._q].copy()

    def velocity(self, state) -> np.ndarray:
        """(dim,) the planning joints' velocities of a state [rad/s]."""
        return np.asarray(state)[self._v].copy()

    def time(self, state) -> float:
        """The simulation time of a state [s]."""
        return float(np.asarray(state)[0])

    def sites(self, state) -> dict:
        """{side: (3,) world position of that sole's centre} of a state [m]."""
        d = self._scratch
        mujoco.mj_setState(self.robot.model, d, np.asarray(state), INTEGRATION)
        mujoco.mj_kinematics(self.robot.model, d)
        return {s: d.site_xpos[sid].copy() for s, sid in self.robot.sites.items()}

    def contacts(self, state) -> dict:
        """{side: whether that sole touches the ground} in a state (its touch sensor above the
        thresholds' support force, as the segments judge support)."""
        m, d = self.robot.model, self._scratch
        mujoco.mj_setState(m, d, np.asarray(state), INTEGRATION)
        mujoco.mj_forward(m, d)
        force = self.config.thresholds.support.force
        touch = {Support.LEFT: "l_touch", Support.RIGHT: "r_touch"}
        return {side: bool(d.sensordata[self._s[k]][0] > force) for side, k in touch.items()}

    def root_frame(self, state) -> tuple[np.ndarray, np.ndarray]:
        """((3,) position, (3, 3) rotation) of the floating root body in the world in a state:
        a world point p lies at ``rotation.T @ (p - position)`` in the root frame (the frame of
        :class:`robots.sim.LegIK`) [m]."""
        m, d = self.robot.model, self._scratch
        mujoco.mj_setState(m, d, np.asarray(state), INTEGRATION)
        mujoco.mj_kinematics(m, d)
        b = self.robot.root_body
        return d.xpos[b].copy(), d.xmat[b].reshape(3, 3).copy()

    def balance(self, state) -> tuple[np.ndarray, np.ndarray]:
        """((2,) centre of mass, (2,) capture point) of a state, horizontal, world [m]."""
        m, d = self.robot.model, self._scratch
        mujoco.mj_setState(m, d, np.asarray(state), INTEGRATION)
        mujoco.mj_forward(m, d)
        cp = self.capture_point(d)
        return d.subtree_com[self.robot.root_body][:2].copy(), cp

    def capturable_on(self, state, side: Support) -> bool:
        """Whether a state's capture point lies inside ``side``'s sole alone (by the
        thresholds' capture margin, 0 where it is None): would lifting the other sole here
        pass the segments' capture check?"""
        m, d = self.robot.model, self._scratch
        mujoco.mj_setState(m, d, np.asarray(state), INTEGRATION)
        mujoco.mj_forward(m, d)
        margin = self.config.capture_margin or 0.0
        return self._capturable(d, side is Support.LEFT, side is Support.RIGHT, margin)

    # -- segments ----------------------------------------------------------------------------
    def commands(self, state, q_target) -> np.ndarray:
        """(n_steps, nu) servo commands of a segment from ``state`` toward ``q_target``."""
        r = self.robot
        q0 = r.full(self.configuration(state))
        cmd = q0 + (r.full(q_target) - q0) * self._lead
        cmd = np.clip(cmd, r.lower, r.upper)
        return servo_targets(q0[None], cmd[None], self.n_steps, self._dt, 0, r.max_speed,
                             self._gain)[0]  # fmt: skip

    def expand(self, parent_state, q_target) -> SegmentExpansion:
        """One segment (see the module docstring).

        Args:
            parent_state: (nstate,) the state to start from.
            q_target: (dim,) the configuration to reach at the segment's end [rad].

        Raises:
            InvalidConfigurationError: a state of the wrong shape or not finite, or a target of
                the wrong shape (a NaN or out-of-limit target is an invalid expansion).
        """
        st = self.check_state(parent_state)
        qt = np.asarray(q_target, dtype=np.float64)
        if qt.shape != (self.robot.dim,):
            raise InvalidConfigurationError(
                f"q_target must have shape ({self.robot.dim},); got {qt.shape}"
            )
        bad = self.robot.violations(qt[None])[0]
        if bad:
            return SegmentExpansion(False, None, f"q_target rejected: {bad}", None)
        self.calls += 1
        ctrl = self.commands(st, qt)
        reason, sup, tilt, end = self._simulate(st, ctrl, settle=False)
        return SegmentExpansion(reason == "ok", end, reason, ctrl, sup, tilt)

    def _simulate(self, state, ctrl, settle: bool):
        """Step ``ctrl`` (n, nu) from ``state``; (reason, end support, max tilt, end state)."""
        m, d, s = self.robot.model, self._data, self._s
        cfg, vt = self.config.thresholds, self.config.vertex_tilt_deg
        cm = self.config.capture_margin
        mujoco.mj_setState(m, d, state, INTEGRATION)
        n = len(ctrl)
        sens = np.empty((n, m.nsensordata))
        z = np.empty(n)
        tail = n - min(n - 1, self._settle_steps)  # the step the settle window starts after
        state_q_tail = None
        for k in range(n):
            if k == tail:
                state_q_tail = d.qpos[self.robot.qpos_index].copy()
            d.ctrl[:] = ctrl[k]
            mujoco.mj_step(m, d)
            z[k] = d.qpos[self.robot.root_qpos + 2]
            if k:
                sens[k - 1] = d.sensordata  # sensors of the state before this step
        end = self._get(d)
        sc = self._scratch  # the end state's sensors, without touching the simulation
        mujoco.mj_setState(m, sc, end, INTEGRATION)
        mujoco.mj_forward(m, sc)
        sens[n - 1] = sc.sensordata
        tilt = np.degrees(np.arccos(np.clip(sens[:, s["up"]][:, 2], -1, 1)))
        gyro = np.linalg.norm(sens[:, s["gyro"]], axis=-1)
        force = cfg.support.force
        lt, rt = sens[:, s["l_touch"]][:, 0] > force, sens[:, s["r_touch"]][:, 0] > force
        nonfoot = (sens[:, s["robot_floor"]][:, 0] - sens[:, s["l_floor"]][:, 0]
                   - sens[:, s["r_floor"]][:, 0])  # fmt: skip
        run = best = 0
        for touching in lt | rt:
            run = 0 if touching else run + 1
            best = max(best, run)
        sup = Support.of(bool(lt[-1]), bool(rt[-1]))
        if z.min() < cfg.fall_height or tilt.max() > cfg.fall_tilt_deg:
            reason = "fell"
        elif nonfoot.max() > 0:
            reason = "ground contact other than the feet"
        elif sens[:, s["self_contact"]][:, 0].max() > 0:
            reason = "self-collision"
        elif tilt.max() > cfg.max_tilt_deg:
            reason = "tilt"
        elif gyro.max() > cfg.max_gyro:
            reason = "gyro"
        elif best > cfg.max_airborne_steps:
            reason = "support lost"
        elif not settle and vt is not None and tilt[-1] > vt:
            reason = "tilt at the vertex"
        elif not settle and cm is not None and not self._capturable(sc, lt[-1], rt[-1], cm):
            reason = "capture point outside support"
        elif settle and (
            self._mean_speed(state_q_tail, end) > cfg.settle_speed or gyro[-1] > cfg.settle_gyro
        ):
            reason = "did not settle"
        else:
            reason = "ok"
        return reason, sup, float(tilt.max()), end

    def capture_point(self, data: mujoco.MjData) -> np.ndarray:
        """(2,) the capture point of ``data`` (after ``mj_forward``) in the world [m]."""
        m = self.robot.model
        mujoco.mj_subtreeVel(m, data)
        r = self.robot.root_body
        com, vel = data.subtree_com[r], data.subtree_linvel[r]
        g = float(np.linalg.norm(m.opt.gravity)) or 9.81
        return com[:2] + vel[:2] * np.sqrt(max(com[2], 1e-6) / g)

    def _capturable(self, data, left: bool, right: bool, margin: float) -> bool:
        corners = []
        for side, down in (("l", left), ("r", right)):
            if not down:
                continue
            sid = self.robot.sites[side]
            hx, hy = self.robot.sole_half[side]
            rot = data.site_xmat[sid].reshape(3, 3)
            for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                corners.append((data.site_xpos[sid] + rot @ np.array([sx * hx, sy * hy, 0]))[:2])
        if not corners:
            return False
        return _inside_convex_hull(self.capture_point(data), np.array(corners), margin)

    SETTLE_WINDOW_S = 0.05
    """Time [s] over which "did not settle" measures the joints' mean speed (displacement over
    the window / its duration). The instantaneous speed is no measure of rest here: a
    saturated servo on a light link (a swing foot joint with a 2 N m force range) can chatter
    at +-2 rad/s from step to step while the joint stays put (measured after a dynamic kick
    arrival; the quasi-static evaluator, starting at rest, does not excite it)."""

    def _mean_speed(self, q_before, end) -> float:
        if q_before is None:
            return float(np.abs(end[self._vall]).max())
        q_end = end[1 + self.robot.qpos_index]
        return float(np.abs(q_end - q_before).max()) / (self._settle_steps * self._dt)

    def hold(self, state, q=None) -> SegmentExpansion:
        """Command q (default: the state's own configuration) for ``hold_time`` from ``state``
        and judge it with every threshold, "did not settle" included (the joints' mean speed
        over the last :attr:`SETTLE_WINDOW_S`): would the robot come to rest if the motion
        stopped here?"""
        st = self.check_state(state)
        q = self.configuration(st) if q is None else np.asarray(q, dtype=float)
        full = self.robot.full(q)
        here = self.robot.full(self.configuration(st))[None]
        ctrl = servo_targets(
            here, full[None], self._n_hold, self._dt, 0, self.robot.max_speed, self._gain
        )[0]
        reason, sup, tilt, end = self._simulate(st, ctrl, settle=True)
        return SegmentExpansion(reason == "ok", end, reason, ctrl, sup, tilt)

    def replay(self, start_state, segments) -> list[np.ndarray]:
        """Run a path's segment commands as one continuous simulation from ``start_state``.

        Args:
            start_state: (nstate,) the path's root state.
            segments: the path's per-segment (n_steps, nu) commands, in order.

        Returns:
            The state after each segment (one MjData, stepped without a restore in between).
        """
        m, d = self.robot.model, mujoco.MjData(self.robot.model)
        mujoco.mj_setState(m, d, self.check_state(start_state), INTEGRATION)
        out = []
        for ctrl in segments:
            for row in np.asarray(ctrl):
                d.ctrl[:] = row
                mujoco.mj_step(m, d)
            out.append(self._get(d))
        return out


def _inside_convex_hull(p: np.ndarray, pts: np.ndarray, margin: float) -> bool:
    """Whether the point p (2,) lies inside the convex hull of pts (N, 2), at least
    ``margin`` from every edge [m] (Andrew's monotone chain)."""
    pts = np.unique(pts, axis=0)
    if len(pts) < 3:
        return False
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    hull = lower[:-1] + upper[:-1]  # counter-clockwise
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        edge = b - a
        n = np.linalg.norm(edge)
        if n == 0:
            continue
        if cross(a, b, p) / n < margin:  # signed distance to the left of a -> b
            return False
    return True


__all__ = ["INTEGRATION", "StateRolloutConfig", "SegmentExpansion", "StatefulRollout"]
