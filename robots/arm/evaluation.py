"""The arm's evaluator: joint limits and MuJoCo collision detection along each edge q_from ->
q_to, optionally a servo rollout judged in physics (the planners' evaluator contract)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from planners import EvaluationResult

from ..exceptions import InvalidConfigurationError
from .robot import Arm


@dataclass(frozen=True)
class ArmEvaluatorConfig:
    """How edges are checked.

    Attributes:
        resolution: the largest joint step between consecutive checked configurations of an
            edge [rad]; an edge of largest joint change L is checked at ceil(L / resolution) + 1
            evenly spaced configurations, both ends included. Between checks a point moves at
            most sum_i r_i |dq_i| (r_i its distance from joint i's axis): 17 mm per joint at
            the arm's reach (0.855 m), less than the thinnest link's radius (40 mm) when one
            joint dominates the edge, but not a guarantee when all seven move together.
        allowed_contacts: geom name pairs that may touch (the wipe task's ("pad", "table")).
        allowed_depth: an allowed pair penetrating deeper than this is a collision all the
            same [m].
        servo: also simulate the edge: the arm at rest at q_from, its position servos commanded
            along the straight line to q_to and held there; contacts are checked at every
            physics step, and the joints must stay within their speed limits and settle at q_to.
        speed_fraction: in the servo rollout the command moves the fastest-moving joint at this
            fraction of its speed limit, in (0, 1].
        settle_time: time the command is held at q_to [s].
        settle_tol: after settling, every joint within this of q_to [rad].
        settle_speed: after settling, every joint slower than this [rad/s].
    """

    resolution: float = 0.02
    allowed_contacts: tuple[tuple[str, str], ...] = ()
    allowed_depth: float = 0.005
    servo: bool = False
    speed_fraction: float = 0.5
    settle_time: float = 0.3
    settle_tol: float = 0.01
    settle_speed: float = 0.05

    def __post_init__(self) -> None:
        for name in ("resolution", "allowed_depth", "settle_time", "settle_tol", "settle_speed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InvalidConfigurationError(f"{name} must be a finite number; got {v!r}")
            if v <= 0:
                raise InvalidConfigurationError(f"{name} must be > 0; got {v!r}")
        sf = self.speed_fraction
        if isinstance(sf, bool) or not isinstance(sf, (int, float)) or not 0 < sf <= 1:
            raise InvalidConfigurationError(f"speed_fraction must be in (0, 1]; got {sf!r}")
        for pair in self.allowed_contacts:
            if len(pair) != 2 or not all(isinstance(n, str) for n in pair):
                raise InvalidConfigurationError(
                    f"allowed_contacts must hold pairs of geom names; got {pair!r}"
                )


class ArmEvaluator:
    """Judge edges q_from -> q_to of the arm: ``evaluate(q_from (B, 7), q_to (B, 7))``.

    Reasons: "ok"; "q_from rejected: ..." / "q_to rejected: ..." (NaN or a joint outside its
    limits; every configuration of the straight edge is then within the limits too, as the
    limits are a box); "collision: <geom>/<geom>" (the first contact found at a checked
    configuration; the table and the obstacle are geoms "table" and "obstacle"); with
    ``servo`` also "collision in rollout: <geom>/<geom>", "speed limit: <joint>" and "did not
    settle".

    Args:
        arm: the arm.
        config: resolution, allowed contacts, servo rollout.

    Raises:
        InvalidConfigurationError: an allowed contact names a geom the model lacks.
    """

    def __init__(self, arm: Arm, config: ArmEvaluatorConfig | None = None) -> None:
        self.arm = arm
        self.config = cfg = config or ArmEvaluatorConfig()
        m = arm.model
        self._allowed = set()
        for a, b in cfg.allowed_contacts:
            ids = []
            for n in (a, b):
                try:
                    ids.append(m.geom(n).id)
                except KeyError:
                    raise InvalidConfigurationError(f"the model has no geom named {n!r}") from None
            self._allowed.add(frozenset(ids))
        self._data = mujoco.MjData(m)
        self.calls = 0
        self.samples = 0

    def close(self) -> None:
        """Nothing to release (the evaluators' common ``close``)."""

    # --------------------------------------------------------------------------- kinematic

    def collision(self, q: np.ndarray) -> str:
        """ "" if configuration q (7,) [rad] is collision-free, else "<geom>/<geom>"."""
        m, d = self.arm.model, self._data
        d.qpos[self.arm.qpos_index] = q
        mujoco.mj_fwdPosition(m, d)
        return self._contact(d)

    def _contact(self, d: mujoco.MjData) -> str:
        m = self.arm.model
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if frozenset((g1, g2)) in self._allowed and c.dist > -self.config.allowed_depth:
                continue
            return f"{m.geom(g1).name}/{m.geom(g2).name}"
        return ""

    def edge_points(self, q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
        """(n, 7) the configurations checked on an edge (7,) -> (7,), both ends included."""
        n = int(math.ceil(float(np.abs(q_to - q_from).max()) / self.config.resolution)) + 1
        s = np.linspace(0.0, 1.0, max(n, 2))[:, None]
        return q_from + s * (q_to - q_from)

    def _edge(self, qf: np.ndarray, qt: np.ndarray) -> str:
        for q in self.edge_points(qf, qt):
            hit = self.collision(q)
            if hit:
                return f"collision: {hit}"
        if self.config.servo:
            return self._rollout(qf, qt)
        return "ok"

    # --------------------------------------------------------------------------- physics

    def _steps(self, qf: np.ndarray, qt: np.ndarray):
        """Run the servo rollout of one edge, yielding the MjData after each physics step."""
        arm, cfg, m, d = self.arm, self.config, self.arm.model, self._data
        move = float((np.abs(qt - qf) / (cfg.speed_fraction * arm.max_speed)).max())
        n_move = max(1, int(math.ceil(move / m.opt.timestep)))
        n_hold = int(math.ceil(cfg.settle_time / m.opt.timestep))
        mujoco.mj_resetData(m, d)
        d.qpos[arm.qpos_index] = qf
        d.ctrl[:] = qf
        mujoco.mj_forward(m, d)
        for k in range(n_move + n_hold):
            d.ctrl[:] = qf + min(1.0, (k + 1) / n_move) * (qt - qf)
            mujoco.mj_step(m, d)
            yield d

    def _rollout(self, qf: np.ndarray, qt: np.ndarray) -> str:
        arm, cfg = self.arm, self.config
        for d in self._steps(qf, qt):
            hit = self._contact(d)
            if hit:
                return f"collision in rollout: {hit}"
            fast = np.flatnonzero(np.abs(d.qvel[arm.dof_index]) > arm.max_speed)
            if len(fast):
                return f"speed limit: {arm.joint_names[int(fast[0])]}"
        q, v = d.qpos[arm.qpos_index], d.qvel[arm.dof_index]
        if np.abs(q - qt).max() > cfg.settle_tol or np.abs(v).max() > cfg.settle_speed:
            return "did not settle"
        return "ok"

    def rollout_trajectory(self, q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
        """The servo rollout of one edge (7,) -> (7,) [rad].

        Returns:
            (S, 7) joint angles after each physics step [rad].
        """
        qf, qt = (self.arm.check(q, n) for q, n in ((q_from, "q_from"), (q_to, "q_to")))
        return np.array([d.qpos[self.arm.qpos_index].copy() for d in self._steps(qf, qt)])

    # --------------------------------------------------------------------------- contract

    def evaluate(self, q_from, q_to) -> EvaluationResult:
        """Judge B edges.

        Args:
            q_from: (B, 7) start configurations [rad] (tensor or array).
            q_to: (B, 7) end configurations [rad].

        Returns:
            An :class:`planners.EvaluationResult`: ``valid`` (B,) bool tensor and B reasons.

        Raises:
            InvalidConfigurationError: q_from and q_to are not both of shape (B, 7).
        """
        qf, qt = (
            np.asarray(q.detach().cpu() if isinstance(q, torch.Tensor) else q, dtype=float)
            for q in (q_from, q_to)
        )
        n = self.arm.dim
        if qf.ndim != 2 or qf.shape[1] != n or qt.shape != qf.shape:
            raise InvalidConfigurationError(
                f"q_from and q_to must both have shape (B, {n}); got {qf.shape} and {qt.shape}"
            )
        self.calls += 1
        self.samples += len(qf)
        bad_f, bad_t = self.arm.violations(qf), self.arm.violations(qt)
        reasons = []
        for i in range(len(qf)):
            if bad_f[i]:
                reasons.append(f"q_from rejected: {bad_f[i]}")
            elif bad_t[i]:
                reasons.append(f"q_to rejected: {bad_t[i]}")
            else:
                reasons.append(self._edge(qf[i], qt[i]))
        valid = torch.tensor([r == "ok" for r in reasons], dtype=torch.bool)
        return EvaluationResult(valid, reasons)


__all__ = ["ArmEvaluatorConfig", "ArmEvaluator"]
