"""Judging expansions by MuJoCo rollouts: placed at q_from, servos commanded to q_to."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import torch
from mujoco import rollout as mj_rollout

from .exceptions import InvalidConfigurationError
from .khr2hv import Humanoid
from .servo import MAX_SPEED, servo_targets

FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass(frozen=True)
class RolloutConfig:
    """Rollout length and the thresholds that judge it (calibrated in tests/robots).

    Attributes:
        motion_time: time the servos are commanded toward q_to [s].
        settle_time: time held at q_to afterwards, to see the robot come to rest [s].
        ramp: command a linear ramp from q_from to q_to over motion_time (True) or the step
            to q_to at once, as the paper's P servos receive it (False).
        max_speed: the servos' velocity clamp, emulated by rate-limiting targets [rad/s].
        fall_height: torso origin below this height means "fell" [m] (standing: 0.2 m).
        fall_tilt_deg: torso tilt above this means "fell" [deg].
        max_tilt_deg: torso tilt above this (but below a fall) means "tilt" [deg].
        max_gyro: torso angular rate above this means "gyro" [rad/s].
        touch_threshold: a sole touching with more normal force is in contact [N].
        max_airborne_steps: consecutive 5 ms steps with neither sole in contact before
            "support lost".
        settle_speed: at the end, joint speeds (max abs) above this mean "did not settle"
            [rad/s].
        settle_gyro: at the end, torso angular rate above this means "did not settle" [rad/s].
        nthread: threads of ``mujoco.rollout`` for batches.
    """

    motion_time: float = 0.25
    settle_time: float = 0.25
    ramp: bool = False
    max_speed: float = MAX_SPEED
    fall_height: float = 0.12
    fall_tilt_deg: float = 45.0
    max_tilt_deg: float = 20.0
    max_gyro: float = 6.0
    touch_threshold: float = 0.5
    max_airborne_steps: int = 4
    settle_speed: float = 0.5
    settle_gyro: float = 0.5
    nthread: int = 2

    def __post_init__(self) -> None:
        positive = (
            "motion_time", "settle_time", "max_speed", "fall_height", "fall_tilt_deg",
            "max_tilt_deg", "max_gyro", "touch_threshold", "settle_speed", "settle_gyro",
        )  # fmt: skip
        for name in positive:
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise InvalidConfigurationError(f"{name} must be a finite number > 0; got {v!r}")
        for name in ("max_airborne_steps", "nthread"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InvalidConfigurationError(f"{name} must be an integer >= 1; got {v!r}")


@dataclass
class RolloutResult:
    """Verdicts and end states of a batch of expansions.

    Attributes:
        valid: (B,) bool.
        reasons: B strings: "ok", "fell", "tilt", "gyro", "self-collision",
            "ground contact other than the feet", "support lost", "did not settle", or why the
            input was rejected.
        support: B strings, support phase at the end: "left", "right", "double" or "none".
        end_q: (B, 10) planning configuration reached at the end.
        end_state: (B, nstate) full MuJoCo state at the end (mjSTATE_FULLPHYSICS).
        max_tilt_deg: (B,) largest torso tilt during the rollout.
        max_gyro: (B,) largest torso angular rate [rad/s].
        trajectory: (B, T, 10) planning joints at every 5 ms step (if requested), else None.
        stances: B strings, the foot each sample was placed on ("l" or "r").
    """

    valid: torch.Tensor
    reasons: list[str]
    support: list[str]
    end_q: np.ndarray
    end_state: np.ndarray
    max_tilt_deg: np.ndarray
    max_gyro: np.ndarray
    trajectory: np.ndarray | None
    stances: list[str]


class RolloutEvaluator:
    """Judge expansions q_from -> q_to of the 10 planning joints by physics, in batches.

    Each sample is placed statically at q_from on the foot that is lower (seed section 5.2:
    "servos set at the start configuration, the body placed accordingly"), its servos are
    commanded to q_to for ``motion_time`` and held for ``settle_time``, and the rollout's
    gyroscope, accelerometer frame, foot touch sensors and contact counters decide whether the
    motion was stable. Batches run through ``mujoco.rollout`` on ``nthread`` threads; a sample's
    outcome does not depend on the rest of its batch.

    NaN or out-of-limit inputs are not simulated: they come back invalid with the reason.

    Args:
        robot: the humanoid.
        config: timing and thresholds.
    """

    def __init__(self, robot: Humanoid, config: RolloutConfig | None = None) -> None:
        self.robot = robot
        self.config = config or RolloutConfig()
        m = robot.model
        self._dt = m.opt.timestep
        self._nstep = int(round((self.config.motion_time + self.config.settle_time) / self._dt))
        self._nmove = int(round(self.config.motion_time / self._dt))
        self._datas = [mujoco.MjData(m) for _ in range(self.config.nthread)]
        self._scratch = mujoco.MjData(m)
        self._nstate = mujoco.mj_stateSize(m, FULL)
        self._runner = mj_rollout.Rollout(nthread=self.config.nthread)
        s = lambda n: slice(m.sensor(n).adr[0], m.sensor(n).adr[0] + m.sensor(n).dim[0])  # noqa: E731
        self._s = {n: s(n) for n in ("gyro", "torso_zaxis", "l_touch", "r_touch", "self_contact",
                                     "l_foot_floor", "r_foot_floor", "robot_floor")}  # fmt: skip
        self.calls = 0
        self.samples = 0

    def close(self) -> None:
        """Stop the rollout thread pool."""
        self._runner.close()

    def _initial_state(self, qpos: np.ndarray) -> np.ndarray:
        d = self._scratch
        mujoco.mj_resetData(self.robot.model, d)
        d.qpos[:] = qpos
        d.qvel[:] = 0
        out = np.empty(self._nstate)
        mujoco.mj_getState(self.robot.model, d, out, FULL)
        return out

    def _controls(self, full_from: np.ndarray, full_to: np.ndarray) -> np.ndarray:
        """(B, 17), (B, 17) -> (B, nstep, nu) servo targets through the velocity clamp."""
        ramp = self._nmove if self.config.ramp else 0
        return servo_targets(full_from, full_to, self._nstep, self._dt, ramp, self.config.max_speed)

    def evaluate(
        self,
        q_from,
        q_to,
        start_state: np.ndarray | None = None,
        record: bool = False,
    ) -> RolloutResult:
        """Simulate and judge a batch of expansions of the 10 planning joints (arms and head
        held at 0).

        Args:
            q_from: (B, 10) start configurations (planning joints) [rad].
            q_to: (B, 10) commanded configurations [rad].
            start_state: optional (B, nstate) MuJoCo states to start from instead of placing the
                robot statically at q_from (used to record continuous motions).
            record: also return the (B, T, 10) joint trajectory at every step.

        Returns:
            A :class:`RolloutResult`.

        Raises:
            InvalidConfigurationError: q_from and q_to are not both of shape (B, 10).
        """
        qf, qt = _as_batch(q_from, q_to, 10)
        return self._run(qf, qt, self.robot.full(qf), self.robot.full(qt), start_state, record)

    def evaluate_full(self, q_from, q_to, record: bool = False) -> RolloutResult:
        """Like :meth:`evaluate`, with all 17 joints (legs, arms, head) commanded.

        Args:
            q_from: (B, 17) start configurations in ``robot.joint_names`` order [rad].
            q_to: (B, 17) commanded configurations [rad].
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
        stances = ["l"] * b
        end_state = np.full((b, self._nstate), np.nan)
        end_q = np.full((b, 10), np.nan)
        support = ["none"] * b
        tilt_max = np.full(b, np.nan)
        gyro_max = np.full(b, np.nan)
        traj = np.full((b, self._nstep, 10), np.nan) if record else None
        if run:
            init = np.empty((len(run), self._nstate))
            for k, i in enumerate(run):
                if start_state is not None:
                    init[k] = start_state[i]
                else:
                    placed = self.robot.place_on_foot(qf[i])
                    stances[i] = placed.stance
                    qpos = placed.qpos.copy()
                    qpos[7:] = full_from[i]
                    init[k] = self._initial_state(qpos)
            ctrl = self._controls(full_from[run], full_to[run])
            state, sens = self._runner.rollout(self.robot.model, self._datas, init, ctrl)
            verdicts = self._judge(state, sens)
            cols = 1 + 7 + self.robot.planning_index
            for k, i in enumerate(run):
                reasons[i], support[i], tilt_max[i], gyro_max[i] = verdicts[k]
                end_state[i] = state[k, -1]
                end_q[i] = state[k, -1, cols]
                if record:
                    traj[i] = state[k][:, cols]
        valid = torch.tensor([r == "ok" for r in reasons], dtype=torch.bool)
        return RolloutResult(
            valid, reasons, support, end_q, end_state, tilt_max, gyro_max, traj, stances
        )

    def _judge(self, state: np.ndarray, sens: np.ndarray) -> list[tuple[str, str, float, float]]:
        """Per rollout: (reason, end support, max tilt [deg], max gyro [rad/s])."""
        cfg, m, s = self.config, self.robot.model, self._s
        # sensordata[:, k] belongs to the state before step k; add the final state's sensors
        final = np.empty((len(state), m.nsensordata))
        d = self._scratch
        for k in range(len(state)):
            mujoco.mj_setState(m, d, state[k, -1], FULL)
            mujoco.mj_forward(m, d)
            final[k] = d.sensordata
        sens = np.concatenate([sens[:, 1:], final[:, None]], axis=1)  # sensors at each new state
        torso_z = state[:, :, 1 + 2]
        tilt = np.degrees(np.arccos(np.clip(sens[:, :, s["torso_zaxis"]][..., 2], -1, 1)))
        gyro = np.linalg.norm(sens[:, :, s["gyro"]], axis=-1)
        lt, rt = sens[:, :, s["l_touch"]][..., 0], sens[:, :, s["r_touch"]][..., 0]
        selfc = sens[:, :, s["self_contact"]][..., 0]
        nonfoot = (sens[:, :, s["robot_floor"]][..., 0] - sens[:, :, s["l_foot_floor"]][..., 0]
                   - sens[:, :, s["r_foot_floor"]][..., 0])  # fmt: skip
        qvel_joints = state[:, -1, 1 + m.nq + 6 : 1 + m.nq + m.nv]
        out = []
        for k in range(len(state)):
            touching = (lt[k] > cfg.touch_threshold) | (rt[k] > cfg.touch_threshold)
            airborne = _longest_run(~touching)
            left, right = lt[k, -1] > cfg.touch_threshold, rt[k, -1] > cfg.touch_threshold
            sup = "double" if left and right else "left" if left else "right" if right else "none"
            if torso_z[k].min() < cfg.fall_height or tilt[k].max() > cfg.fall_tilt_deg:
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


def _longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True in a 1-D bool array."""
    best = cur = 0
    for v in mask:
        cur = cur + 1 if v else 0
        best = max(best, cur)
    return best


__all__ = ["RolloutConfig", "RolloutEvaluator", "RolloutResult"]
