"""Goals of the stateful planners (:class:`planners.state_tree.StateGoal`) judged in physics:
a configuration to arrive at, or a placement of both feet in the world.

Both end with a hold (:meth:`robots.sim.StatefulRollout.hold`): a state counts as reached only
if, with the motion stopped there, the robot comes to rest in the required support phase.
The hold is run only for states already within tolerance, and counted as a sample.
"""

from __future__ import annotations

import time

import numpy as np

from planners.state_tree import GoalAssessment

from ..exceptions import InvalidConfigurationError
from .state_rollout import StatefulRollout
from .support import Support


def _support(value) -> Support | None:
    if value is None:
        return None
    s = Support.parse(value)
    if s is Support.NONE:
        raise InvalidConfigurationError("an end support must be 'double', 'left' or 'right'")
    return s


class _HeldGoal:
    def __init__(self, rollout: StatefulRollout, end_support) -> None:
        if not isinstance(rollout, StatefulRollout):
            raise InvalidConfigurationError(
                f"rollout must be a StatefulRollout; got {type(rollout).__name__}"
            )
        self.rollout, self.end_support = rollout, _support(end_support)

    def _held(self, state, distance: float) -> GoalAssessment:
        t0 = time.perf_counter()
        h = self.rollout.hold(state)
        reason = h.reason
        if reason == "ok" and self.end_support is not None and h.support is not self.end_support:
            reason = f"wrong support: {h.support} (the goal ends in {self.end_support})"
        return GoalAssessment(distance, reason == "ok", reason if reason == "ok" else
                              f"hold: {reason}", time.perf_counter() - t0, 1)  # fmt: skip


class ConfigurationStateGoal(_HeldGoal):
    """Arrive within ``tolerance`` of q (Euclidean [rad]) and come to rest there.

    Args:
        rollout: the stateful evaluator (for the hold).
        q: (dim,) goal configuration [rad].
        tolerance: [rad], > 0.
        end_support: the support phase the hold must end in, or None.
        velocity: (dim,) the velocity the goal bias aims a phase-space planner at [rad/s]
            (default 0: arrive at rest).
        max_speed: a state whose planning joints move faster than this (max abs) is not yet
            within the goal [rad/s]; None: any speed (the hold alone decides).
    """

    def __init__(
        self, rollout, q, tolerance: float, end_support=None, velocity=None, max_speed=None
    ) -> None:
        super().__init__(rollout, end_support)
        self.target = np.asarray(rollout.robot.check(q, "goal"), dtype=np.float64).copy()
        if not (isinstance(tolerance, int | float) and np.isfinite(tolerance) and tolerance > 0):
            raise InvalidConfigurationError(f"tolerance must be a number > 0; got {tolerance!r}")
        self.tolerance = float(tolerance)
        v = np.zeros_like(self.target) if velocity is None else np.asarray(velocity, float)
        if v.shape != self.target.shape or not np.isfinite(v).all():
            raise InvalidConfigurationError(f"velocity must be finite of shape {self.target.shape}")
        self.target_velocity = v
        if max_speed is not None and not (
            isinstance(max_speed, int | float) and np.isfinite(max_speed) and max_speed > 0
        ):
            raise InvalidConfigurationError(f"max_speed must be None or > 0; got {max_speed!r}")
        self.max_speed = max_speed

    def assess(self, state) -> GoalAssessment:
        d = float(np.linalg.norm(self.rollout.configuration(state) - self.target))
        if d > self.tolerance:
            return GoalAssessment(d, False, "not within tolerance")
        if self.max_speed is not None:
            if float(np.abs(self.rollout.velocity(state)).max()) > self.max_speed:
                return GoalAssessment(d, False, "not within tolerance")
        return self._held(state, d)


class WorldPlacementGoal(_HeldGoal):
    """Put both soles' centres within ``tolerance`` of world positions (x, y; the soles must
    be down, which the hold's support check decides) and come to rest in ``end_support``.

    Reached needs each sole within ``tolerance`` at the state, then the hold. The distance
    (the planner's measure of progress, which ranks vertices) is the root sum of squares of
    the two feet's horizontal errors [m]; with ``start`` (where the soles stood), a sole that
    has stepped (moved more than ``tolerance`` from its start), is down and lies outside
    ``tolerance`` adds its whole step (its placement's distance from its start) to its
    error: a planted miss costs a step again, so a vertex that has put one foot down off its
    mark does not outrank one still on the way to a good landing.

    Args:
        rollout: the stateful evaluator.
        left, right: (2,) or (3,) world positions of the sole centres [m] (z is ignored).
        q: (dim,) the configuration the goal bias steers toward (the demonstration's end).
        tolerance: per foot [m], > 0.
        end_support: default "double".
        start: {side: (2,) or (3,) world position} of the soles at the start, or None (the
            distance is the plain root sum of squares).
    """

    def __init__(self, rollout, left, right, q, tolerance: float = 0.01, end_support="double",
                 start=None):  # fmt: skip
        super().__init__(rollout, end_support)
        self.feet = {}
        for side, p in ((Support.LEFT, left), (Support.RIGHT, right)):
            a = np.asarray(p, dtype=np.float64).reshape(-1)
            if a.shape not in ((2,), (3,)) or not np.isfinite(a).all():
                raise InvalidConfigurationError(f"{side} placement must be finite (2,) or (3,)")
            self.feet[side] = a[:2].copy()
        self.start = None
        if start is not None:
            self.start = {}
            for side in (Support.LEFT, Support.RIGHT):
                a = np.asarray(start[side] if side in start else start[str(side)],
                               dtype=np.float64).reshape(-1)  # fmt: skip
                if a.shape not in ((2,), (3,)) or not np.isfinite(a).all():
                    raise InvalidConfigurationError(f"{side} start must be finite (2,) or (3,)")
                self.start[side] = a[:2].copy()
        if not (isinstance(tolerance, int | float) and np.isfinite(tolerance) and tolerance > 0):
            raise InvalidConfigurationError(f"tolerance must be a number > 0; got {tolerance!r}")
        self.tolerance = float(tolerance)
        self.target = np.asarray(rollout.robot.check(q, "goal"), dtype=np.float64).copy()
        self.target_velocity = np.zeros_like(self.target)
        self._ik = None

    LIFT = 0.02
    """[m] how high the second step's steering lifts a swing sole above the stance sole."""

    SHIFT = 0.005
    """[m] the most the weight shift moves the pelvis in one goal-biased step: one segment
    (0.04 s) moving it 45 mm, the whole way over the stance sole (measured on a walk), would throw
    the capture point (the CoM moved on by its velocity) out of the support."""

    def target_for(self, state) -> np.ndarray | None:
        """(dim,) the configuration the goal bias aims at from ``state``, or None (then it aims
        at :attr:`target`); the leg IK (:class:`robots.sim.LegIK`, soles parallel to the root
        body) of:

        - one sole on the ground (the stance): the stance sole where it is and the swing sole
          above its placement (x, y), at the stance sole's height plus the lesser of its
          present height and its horizontal distance to the placement, so that it comes down
          as it arrives;
        - both on the ground, one within ``tolerance`` of its placement (it has landed: the
          stance) and the other not: the weight shift before the next step. Both soles where
          they are and the root moved horizontally toward the stance sole by its centre minus
          the centre of mass, at most :attr:`SHIFT` (the pelvis on its way over the stance
          sole); once the capture point lies inside
          the stance sole alone (:meth:`robots.sim.StatefulRollout.capturable_on`), the swing
          sole also lifted :attr:`LIFT` above the stance sole's height where it is.

        None in other double support, in no support, or where the IK finds no configuration
        within the joint limits (for the weight shift: where it reaches none of 1, 1/2 and 1/4
        of the shift)."""
        down = self.rollout.contacts(state)
        sites = self.rollout.sites(state)
        pos, rot = self.rollout.root_frame(state)
        if sum(down.values()) == 1:
            stance = next(s for s, v in down.items() if v)
            swing = next(s for s, v in down.items() if not v)
            p_st, p_sw = sites[stance], sites[swing]
            horizontal = float(np.linalg.norm(p_sw[:2] - self.feet[swing]))
            height = min(max(float(p_sw[2] - p_st[2]), 0.0), horizontal)
            want = np.array([*self.feet[swing], p_st[2] + height])
            targets = {stance: rot.T @ (p_st - pos), swing: rot.T @ (want - pos)}
        elif all(down.values()):
            err = self.errors(state)
            landed = [s for s, e in err.items() if e <= self.tolerance]
            if len(landed) != 1:
                return None
            stance = landed[0]
            swing = next(s for s in err if s != stance)
            com, _ = self.rollout.balance(state)
            want = sites[swing].copy()
            if self.rollout.capturable_on(state, stance):
                want[2] = sites[stance][2] + self.LIFT
            shift = sites[stance][:2] - com
            shift *= min(1.0, self.SHIFT / max(float(np.linalg.norm(shift)), 1e-12))
            for part in (1.0, 0.5, 0.25):  # as much of the shift as the legs reach
                root = pos + part * np.array([*shift, 0.0])
                targets = {stance: rot.T @ (sites[stance] - root), swing: rot.T @ (want - root)}
                q = self._solve(targets, state)
                if q is not None:
                    return q
            return None
        else:
            return None
        return self._solve(targets, state)

    def _solve(self, targets: dict, state) -> np.ndarray | None:
        """The leg IK of {side: (3,) root-frame sole target [m]} from ``state``'s
        configuration, or None where it finds none within the joint limits."""
        from ..exceptions import RobotError

        if self._ik is None:
            from .ik import LegIK

            self._ik = LegIK(self.rollout.robot)
        try:
            return self._ik.solve(np.stack([targets[Support.LEFT], targets[Support.RIGHT]]),
                                  self.rollout.configuration(state))  # fmt: skip
        except RobotError:
            return None

    def errors(self, state) -> dict:
        """{side: horizontal error of that sole [m]}."""
        sites = self.rollout.sites(state)
        return {s: float(np.linalg.norm(sites[s][:2] - p)) for s, p in self.feet.items()}

    def distance(self, state, err: dict | None = None) -> float:
        """The measure of progress of a state [m] (see the class docstring)."""
        err = self.errors(state) if err is None else err
        cost = dict(err)
        if self.start is not None and max(err.values()) > self.tolerance:
            sites, down = self.rollout.sites(state), self.rollout.contacts(state)
            for side, e in err.items():
                moved = float(np.linalg.norm(sites[side][:2] - self.start[side]))
                if down[side] and e > self.tolerance and moved > self.tolerance:
                    cost[side] = e + float(np.linalg.norm(self.feet[side] - self.start[side]))
        return float(np.hypot(*cost.values()))

    def assess(self, state) -> GoalAssessment:
        err = self.errors(state)
        d = self.distance(state, err)
        if max(err.values()) > self.tolerance:
            return GoalAssessment(d, False, "not within tolerance")
        return self._held(state, d)


__all__ = ["ConfigurationStateGoal", "WorldPlacementGoal"]
