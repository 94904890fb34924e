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
        hold_time: time a goal check holds the reached configuration to see the robot come to
            rest [s].
    """

    segment_time: float = 0.04
    thresholds: RolloutConfig = RolloutConfig(nthread=1)
    hold_time: float = 0.25

    def __post_init__(self) -> None:
        for name in ("segment_time", "hold_time"):
            v = getattr(self, name)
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
        cfg = self.config.thresholds
        mujoco.mj_setState(m, d, state, INTEGRATION)
        n = len(ctrl)
        sens = np.empty((n, m.nsensordata))
        z = np.empty(n)
        for k in range(n):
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
        elif settle and (
            np.abs(end[self._vall]).max() > cfg.settle_speed or gyro[-1] > cfg.settle_gyro
        ):
            reason = "did not settle"
        else:
            reason = "ok"
        return reason, sup, float(tilt.max()), end

    def hold(self, state, q=None) -> SegmentExpansion:
        """Command q (default: the state's own configuration) for ``hold_time`` from ``state``
        and judge it with every threshold, "did not settle" included: would the robot come to
        rest if the motion stopped here?"""
        st = self.check_state(state)
        q = self.configuration(st) if q is None else np.asarray(q, dtype=float)
        full = self.robot.full(q)
        ctrl = servo_targets(self.robot.full(self.configuration(st))[None], full[None],
                             self._n_hold, self._dt, 0, self.robot.max_speed, self._gain)[0]  # fmt: skip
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


__all__ = ["INTEGRATION", "StateRolloutConfig", "SegmentExpansion", "StatefulRollout"]
