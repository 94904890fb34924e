"""Judging expansions by MuJoCo rollouts: placed at q_from, servos commanded to q_to."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import torch
from mujoco import rollout as mj_rollout

from ..exceptions import InvalidConfigurationError
from .model import Robot
from .servo import servo_targets
from .support import SUPPORT, Support, SupportThresholds

FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
MAX_STEPS = 20_000  # a rollout of at most 100 s at 5 ms: (B, T, nstate) floats must fit in memory


def state_offset(model: mujoco.MjModel, component: mujoco.mjtState, spec=FULL) -> int:
    """Where ``component`` (one mjtState bit of ``spec``) starts in a state vector of ``spec``:
    MuJoCo lays the components out in bit order."""
    c = int(component)
    if not int(spec) & c:
        raise ValueError(f"{component} is not part of the state spec {spec}")
    return mujoco.mj_stateSize(model, int(spec) & (c - 1))


@dataclass(frozen=True)
class RolloutConfig:
    """Rollout length and the thresholds that judge it (calibrated in tests/robots).

    Attributes:
        motion_time: time the servos are commanded toward q_to [s].
        settle_time: time held at q_to afterwards, to see the robot come to rest [s].
        ramp: command a linear ramp from q_from to q_to over motion_time (True) or the step
            to q_to at once, as the paper's P servos receive it (False).
        max_speed: the servos' velocity clamp, emulated by rate-limiting targets [rad/s];
            None: the robot's (``Robot.max_speed``).
        fall_height: root body origin below this height means "fell" [m].
        fall_tilt_deg: root body tilt above this means "fell" [deg].
        max_tilt_deg: root body tilt above this (but below a fall) means "tilt" [deg].
        max_gyro: root body angular rate above this means "gyro" [rad/s].
        support: the support thresholds; a sole whose touch sensor reads more than
            ``support.force`` is in contact.
        max_airborne_steps: consecutive 5 ms steps with neither sole in contact before
            "support lost".
        settle_speed: at the end, joint speeds (max abs) above this mean "did not settle"
            [rad/s].
        settle_gyro: at the end, root body angular rate above this means "did not settle" [rad/s].
        nthread: threads of ``mujoco.rollout`` for batches.
        max_steps: cap on (motion_time + settle_time) / timestep, so that a typo such as
            motion_time=1e5 is refused before it allocates gigabytes.
    """

    motion_time: float = 0.25
    settle_time: float = 0.25
    ramp: bool = False
    max_speed: float | None = None
    fall_height: float = 0.12
    fall_tilt_deg: float = 45.0
    max_tilt_deg: float = 20.0
    max_gyro: float = 6.0
    support: SupportThresholds = SUPPORT
    max_airborne_steps: int = 4
    settle_speed: float = 0.5
    settle_gyro: float = 0.5
    nthread: int = 2
    max_steps: int = MAX_STEPS

    def __post_init__(self) -> None:
        positive = (
            "motion_time", "settle_time", "max_speed", "fall_height", "fall_tilt_deg",
            "max_tilt_deg", "max_gyro", "settle_speed", "settle_gyro",
        )  # fmt: skip
        for name in positive:
            v = getattr(self, name)
            if name == "max_speed" and v is None:
                continue
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise InvalidConfigurationError(f"{name} must be a finite number > 0; got {v!r}")
        if not isinstance(self.support, SupportThresholds):
            raise InvalidConfigurationError(
                f"support must be SupportThresholds; got {self.support!r}"
            )
        for name in ("max_airborne_steps", "nthread", "max_steps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidConfigurationError(f"{name} must be an integer >= 1; got {v!r}")


@dataclass
class RolloutResult:
    """Verdicts and end states of a batch of expansions.

    Attributes:
        valid: (B,) bool numpy array (every field of this layer is numpy).
        reasons: B strings: "ok", "fell", "tilt", "gyro", "self-collision",
            "ground contact other than the feet", "support lost", "did not settle", or why the
            input was rejected.
        support: B :class:`Support` (str enum), the support phase at the end (NONE also for
            rejected inputs).
        end_q: (B, dim) planning configuration reached at the end.
        end_state: (B, nstate) full MuJoCo state at the end (mjSTATE_FULLPHYSICS).
        max_tilt_deg: (B,) largest root body tilt during the rollout.
        max_gyro: (B,) largest root body angular rate [rad/s].
        trajectory: (B, T, dim) planning joints at every step (if requested), else None.
        stances: B :class:`Support`: the foot each sample was placed on; with ``start_state``,
            the lower sole of that state.
    """

    valid: np.ndarray
    reasons: list[str]
    support: list[Support]
    end_q: np.ndarray
    end_state: np.ndarray
    max_tilt_deg: np.ndarray
    max_gyro: np.ndarray
    trajectory: np.ndarray | None
    stances: list[Support]


class RolloutEvaluator:
    """Judge expansions q_from -> q_to of the planning joints by physics, in batches.

    Each sample is placed statically at q_from on the foot that is lower (seed section 5.2:
    "servos set at the start configuration, the body placed accordingly"), its servos are
    commanded to q_to for ``motion_time`` and held for ``settle_time``, and the rollout's
    gyroscope, accelerometer frame, foot touch sensors and contact counters decide whether the
    motion was stable. Batches run through ``mujoco.rollout`` on ``nthread`` threads; a sample's
    outcome does not depend on the rest of its batch.

    NaN or out-of-limit inputs are not simulated: they come back invalid with the reason.

    Args:
        robot: the robot.
        config: timing and thresholds.

    Raises:
        InvalidConfigurationError: motion_time rounds to 0 steps of the model's timestep, or the
            rollout would exceed ``config.max_steps``.
    """

    def __init__(self, robot: Robot, config: RolloutConfig | None = None) -> None:
        if getattr(robot, "fixed_base", False):
            raise InvalidConfigurationError(
                "the rollout evaluator judges a floating base's balance (feet, IMU); this robot "
                "is fixed-base: use its registry driver's evaluator"
            )
        self.robot = robot
        self.config = cfg = config or RolloutConfig()
        m = robot.model
        self._dt = m.opt.timestep
        self._nstep = int(round((cfg.motion_time + cfg.settle_time) / self._dt))
        self._nmove = int(round(cfg.motion_time / self._dt))
        if self._nmove < 1:
            raise InvalidConfigurationError(
                f"motion_time={cfg.motion_time} s is less than one timestep ({self._dt} s)"
            )
        if self._nstep > cfg.max_steps:
            raise InvalidConfigurationError(
                f"motion_time + settle_time = {cfg.motion_time + cfg.settle_time} s is "
                f"{self._nstep} steps of {self._dt} s, more than max_steps={cfg.max_steps}"
            )
        self._max_speed = robot.max_speed if cfg.max_speed is None else cfg.max_speed
        self._gain = robot.servo_gain
        qpos0 = state_offset(m, mujoco.mjtState.mjSTATE_QPOS)
        qvel0 = state_offset(m, mujoco.mjtState.mjSTATE_QVEL)
        self._col_z = qpos0 + robot.root_qpos + 2  # root height
        self._col_q = qpos0 + robot.qpos_index[robot.planning_index]  # planning joints
        self._col_v = qvel0 + robot.dof_index  # actuated joints' speeds
        self._datas = [mujoco.MjData(m) for _ in range(self.config.nthread)]
        self._scratch = mujoco.MjData(m)
        self._nstate = mujoco.mj_stateSize(m, FULL)
        self._runner = mj_rollout.Rollout(nthread=self.config.nthread)
        sp = robot.spec
        names = {
            "gyro": sp.gyro, "up": sp.up_axis, "l_touch": sp.left.touch, "r_touch": sp.right.touch,
            "self_contact": sp.self_contact, "l_floor": sp.left.floor_contact,
            "r_floor": sp.right.floor_contact, "robot_floor": sp.robot_floor,
        }  # fmt: skip
        self._s = {k: _sensor(m, n) for k, n in names.items()}
        self.calls = 0
        self.samples = 0

    def close(self) -> None:
        """Stop the rollout thread pool."""
        self._runner.close()

    def _lower_sole(self, state: np.ndarray) -> Support:
        """The foot whose sole centre is lower in a full state."""
        d = self._scratch
        mujoco.mj_setState(self.robot.model, d, state, FULL)
        mujoco.mj_kinematics(self.robot.model, d)
        z = {s: d.site_xpos[self.robot.sites[s]][2] for s in (Support.LEFT, Support.RIGHT)}
        return Support.LEFT if z[Support.LEFT] <= z[Support.RIGHT] else Support.RIGHT

    def _initial_state(self, qpos: np.ndarray) -> np.ndarray:
        d = self._scratch
        mujoco.mj_resetData(self.robot.model, d)
        d.qpos[:] = qpos
        d.qvel[:] = 0
        out = np.empty(self._nstate)
        mujoco.mj_getState(self.robot.model, d, out, FULL)
        return out

    def _controls(self, full_from: np.ndarray, full_to: np.ndarray) -> np.ndarray:
        """(B, nu), (B, nu) -> (B, nstep, nu) servo targets through the velocity clamp."""
        ramp = self._nmove if self.config.ramp else 0
        return servo_targets(
            full_from, full_to, self._nstep, self._dt, ramp, self._max_speed, self._gain
        )

    def evaluate(
        self,
        q_from,
        q_to,
        start_state: np.ndarray | None = None,
        record: bool = False,
    ) -> RolloutResult:
        """Simulate and judge a batch of expansions of the planning joints (the other actuated
        joints held at 0).

        Args:
            q_from: (B, dim) start configurations (planning joints) [rad].
            q_to: (B, dim) commanded configurations [rad].
            start_state: optional (B, nstate) finite MuJoCo states (mjSTATE_FULLPHYSICS) to start
                from instead of placing the robot statically at q_from (used to record
                continuous motions).
            record: also return the (B, T, dim) joint trajectory at every step.

        Returns:
            A :class:`RolloutResult`.

        Raises:
            InvalidConfigurationError: q_from and q_to are not both of shape (B, dim), or
                start_state is not a finite (B, nstate) array.
        """
        qf, qt = _as_batch(q_from, q_to, self.robot.dim)
        if start_state is not None:
            start_state = self._check_state(start_state, len(qf))
        return self._run(qf, qt, self.robot.full(qf), self.robot.full(qt), start_state, record)

    def _check_state(self, start_state, b: int) -> np.ndarray:
        st = np.asarray(start_state, dtype=float)
        if st.shape != (b, self._nstate):
            raise InvalidConfigurationError(
                f"start_state must have shape ({b}, {self._nstate}); got {st.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(st).all(1))
        if len(bad):
            raise InvalidConfigurationError(f"start_state[{int(bad[0])}] is not finite")
        return st

    def evaluate_full(self, q_from, q_to, record: bool = False) -> RolloutResult:
        """Like :meth:`evaluate`, with every actuated joint commanded.

        Args:
            q_from: (B, nu) start configurations in ``robot.joint_names`` order [rad].
            q_to: (B, nu) commanded configurations [rad].
            record: also return the planning joints' trajectory.
        """
        qf, qt = _as_batch(q_from, q_to, len(self.robot.joint_names))
        idx = self.robot.planning_index
        return self._run(qf[:, idx], qt[:, idx], qf, qt, None, record)

    def _run(self, qf, qt, full_from, full_to, start_state, record) -> RolloutResult:
        b = len(qf)
        self.calls += 1
        self.samples += b
        reasons = [""] * b
        bad_f, bad_t = self.robot.violations(full_from), self.robot.violations(full_to)
        for i in range(b):
            if bad_f[i]:
                reasons[i] = f"q_from rejected: {bad_f[i]}"
            elif bad_t[i]:
                reasons[i] = f"q_to rejected: {bad_t[i]}"
        run = [i for i in range(b) if not reasons[i]]
        n = self.robot.dim
        stances = [Support.NONE] * b
        end_state = np.full((b, self._nstate), np.nan)
        end_q = np.full((b, n), np.nan)
        support = [Support.NONE] * b
        tilt_max = np.full(b, np.nan)
        gyro_max = np.full(b, np.nan)
        traj = np.full((b, self._nstep, n), np.nan) if record else None
        if run:
            init = np.empty((len(run), self._nstate))
            for k, i in enumerate(run):
                if start_state is not None:
                    init[k] = start_state[i]
                    stances[i] = self._lower_sole(init[k])
                else:
                    placed = self.robot.place_on_foot(qf[i])
                    stances[i] = placed.stance
                    qpos = placed.qpos.copy()
                    qpos[self.robot.qpos_index] = full_from[i]
                    init[k] = self._initial_state(qpos)
            ctrl = self._controls(full_from[run], full_to[run])
            state, sens = self._runner.rollout(self.robot.model, self._datas, init, ctrl)
            verdicts = self.judge(state, sens)
            cols = self._col_q
            for k, i in enumerate(run):
                reasons[i], support[i], tilt_max[i], gyro_max[i] = verdicts[k]
                end_state[i] = state[k, -1]
                end_q[i] = state[k, -1, cols]
                if record:
                    traj[i] = state[k][:, cols]
        valid = np.array([r == "ok" for r in reasons], dtype=bool)
        return RolloutResult(
            valid, reasons, support, end_q, end_state, tilt_max, gyro_max, traj, stances
        )

    def judge(self, state: np.ndarray, sens: np.ndarray) -> list[tuple[str, Support, float, float]]:
        """Judge recorded rollouts by this evaluator's thresholds.

        Args:
            state: (B, S, nstate) full states after each step, as ``mujoco.rollout`` returns.
            sens: (B, S, nsensordata) sensor readings, as ``mujoco.rollout`` returns.

        Returns:
            Per rollout: (reason, end support, max tilt [deg], max gyro [rad/s]).
        """
        cfg, m, s = self.config, self.robot.model, self._s
        # sensordata[:, k] belongs to the state before step k; add the final state's sensors
        final = np.empty((len(state), m.nsensordata))
        d = self._scratch
        for k in range(len(state)):
            mujoco.mj_setState(m, d, state[k, -1], FULL)
            mujoco.mj_forward(m, d)
            final[k] = d.sensordata
        sens = np.concatenate([sens[:, 1:], final[:, None]], axis=1)  # sensors at each new state
        root_z = state[:, :, self._col_z]
        tilt = np.degrees(np.arccos(np.clip(sens[:, :, s["up"]][..., 2], -1, 1)))
        gyro = np.linalg.norm(sens[:, :, s["gyro"]], axis=-1)
        lt, rt = sens[:, :, s["l_touch"]][..., 0], sens[:, :, s["r_touch"]][..., 0]
        selfc = sens[:, :, s["self_contact"]][..., 0]
        nonfoot = (sens[:, :, s["robot_floor"]][..., 0] - sens[:, :, s["l_floor"]][..., 0]
                   - sens[:, :, s["r_floor"]][..., 0])  # fmt: skip
        qvel_joints = state[:, -1, self._col_v]
        force = cfg.support.force
        out = []
        for k in range(len(state)):
            touching = (lt[k] > force) | (rt[k] > force)
            airborne = _longest_run(~touching)
            sup = Support.of(bool(lt[k, -1] > force), bool(rt[k, -1] > force))
            if root_z[k].min() < cfg.fall_height or tilt[k].max() > cfg.fall_tilt_deg:
                reason = "fell"
            elif nonfoot[k].max() > 0:
                reason = "ground contact other than the feet"
            elif selfc[k].max() > 0:
                reason = "self-collision"
            elif tilt[k].max() > cfg.max_tilt_deg:
                reason = "tilt"
            elif gyro[k].max() > cfg.max_gyro:
                reason = "gyro"
            elif airborne > cfg.max_airborne_steps:
                reason = "support lost"
            elif np.abs(qvel_joints[k]).max() > cfg.settle_speed or gyro[k, -1] > cfg.settle_gyro:
                reason = "did not settle"
            else:
                reason = "ok"
            out.append((reason, sup, float(tilt[k].max()), float(gyro[k].max())))
        return out


def _as_batch(q_from, q_to, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Two (B, dim) float arrays from tensors or arrays, or a clear shape error."""
    arr = [
        np.asarray(q.detach().cpu() if isinstance(q, torch.Tensor) else q, dtype=float)
        for q in (q_from, q_to)
    ]
    qf, qt = arr
    if qf.ndim != 2 or qf.shape[1] != dim or qt.shape != qf.shape:
        raise InvalidConfigurationError(
            f"q_from and q_to must both have shape (B, {dim}); got {qf.shape} and {qt.shape}"
        )
    return qf, qt


def _sensor(m: mujoco.MjModel, name: str) -> slice:
    try:
        sn = m.sensor(name)
    except KeyError:
        raise InvalidConfigurationError(f"the model has no sensor named {name!r}") from None
    return slice(sn.adr[0], sn.adr[0] + sn.dim[0])


def _longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True in a 1-D bool array."""
    best = cur = 0
    for v in mask:
        cur = cur + 1 if v else 0
        best = max(best, cur)
    return best


__all__ = [
    "RolloutConfig",
    "RolloutEvaluator",
    "RolloutResult",
    "FULL",
    "MAX_STEPS",
    "state_offset",
]
