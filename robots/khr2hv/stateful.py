"""The KHR-2HV's stateful evaluator: :class:`robots.sim.StatefulRollout` on the humanoid, with
the segment time that resolves its servos (P = 10 1/s: a 0.1 s time constant; a 0.04 s segment
is eight 5 ms steps and divides the kick's 0.52 s demonstration into 13)."""

from __future__ import annotations

from ..sim.rollout import RolloutConfig
from ..sim.state_rollout import StatefulRollout, StateRolloutConfig
from .robot import Humanoid, load

SEGMENT_TIME = 0.04
"""[s] one stateful expansion of the KHR-2HV."""


def stateful_evaluator(
    robot: Humanoid | None = None,
    segment_time: float = SEGMENT_TIME,
    thresholds: RolloutConfig | None = None,
) -> StatefulRollout:
    """The humanoid's stateful evaluator (the rollout thresholds of the quasi-static trials
    by default)."""
    cfg = StateRolloutConfig(segment_time, thresholds or RolloutConfig(nthread=1))
    return StatefulRollout(robot or load(), cfg)


__all__ = ["SEGMENT_TIME", "stateful_evaluator"]
