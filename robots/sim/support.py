"""Which feet carry the robot: one :class:`Support` type and one family of thresholds.

A sole *supports* when it touches the floor. Two measurements exist and both thresholds live
here, in :class:`SupportThresholds`:

- kinematic (placement, kinematics): a sole is down when every corner of its rectangle lies
  within ``height`` of the floor (4 mm: recorded joints carry the servos' compliance, which tilts
  a sole by a degree or two);
- dynamic (rollout): a sole is down when its touch sensor reads more than ``force`` of normal
  force (0.5 N, about 3 % of the robot's weight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from ..exceptions import InvalidConfigurationError

_ALIASES = {"l": "left", "r": "right"}
_SIDE_NAMES = ("l", "r", "left", "right")


class Support(str, Enum):
    """Support phase, or a foot side (LEFT, RIGHT).

    A ``str`` enum: ``Support.LEFT == "left"``, so task files and JSON keep plain words.
    :meth:`parse` also accepts the short foot names "l" and "r".
    """

    LEFT = "left"
    RIGHT = "right"
    DOUBLE = "double"
    NONE = "none"

    def __str__(self) -> str:
        return self.value

    @classmethod
    def parse(cls, value) -> Support:
        """A Support from a member, "left"/"right"/"double"/"none", or "l"/"r"."""
        if isinstance(value, cls):
            return value
        try:
            return cls(_ALIASES.get(value, value))
        except ValueError:
            raise InvalidConfigurationError(
                f"unknown support {value!r}; choose among {[s.value for s in cls]} (or 'l', 'r')"
            ) from None

    @classmethod
    def side(cls, value) -> Support:
        """A foot side, LEFT or RIGHT (also from "l"/"r"); anything else is an error."""
        s = cls(_ALIASES.get(value, value)) if value in _SIDE_NAMES else None
        if s is None:
            raise InvalidConfigurationError(
                f"a foot side must be 'left' or 'right' ('l', 'r'); got {value!r}"
            )
        return s

    @property
    def other(self) -> Support:
        """The other foot of a side."""
        return {Support.LEFT: Support.RIGHT, Support.RIGHT: Support.LEFT}[Support.side(self)]

    @classmethod
    def of(cls, left: bool, right: bool) -> Support:
        """The phase from which soles are down."""
        if left and right:
            return cls.DOUBLE
        return cls.LEFT if left else cls.RIGHT if right else cls.NONE


SIDES = (Support.LEFT, Support.RIGHT)


class BySide(dict):
    """A dict keyed by :data:`SIDES` that also answers to "l"/"r" and "left"/"right"."""

    def __init__(self, items=()):
        super().__init__()
        for k, v in dict(items).items():
            self[k] = v

    def __getitem__(self, key):
        return super().__getitem__(Support.side(key))

    def __setitem__(self, key, value):
        super().__setitem__(Support.side(key), value)

    def __contains__(self, key):
        try:
            return super().__contains__(Support.side(key))
        except (InvalidConfigurationError, TypeError):
            return False

    def get(self, key, default=None):
        return self[key] if key in self else default


@dataclass(frozen=True)
class SupportThresholds:
    """The one threshold family that decides support (see the module docstring).

    Attributes:
        height: a sole is down when every corner is within this height of the floor [m].
        force: a sole is down when its touch sensor reads more than this normal force [N].
    """

    height: float = 4e-3
    force: float = 0.5

    def __post_init__(self) -> None:
        for name in ("height", "force"):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v <= 0
            ):
                raise InvalidConfigurationError(f"{name} must be a finite number > 0; got {v!r}")


SUPPORT = SupportThresholds()


class EndSupport:
    """A planner goal's arrival check (:meth:`planners.Goal.check_arrival`): the edge into the
    goal must end in a support phase, as the rollout that judged it reports it.

    Args:
        support: the phase the task ends in ("double", "left", "right"; "l"/"r" too).

    Called with the evaluator's result for the one arriving edge (a
    :class:`robots.sim.RolloutResult`, or anything with a ``support`` list; None where the
    evaluator failed), it returns "ok" or "wrong support: <got> (the task ends in <want>)".
    """

    def __init__(self, support) -> None:
        s = Support.parse(support)
        if s is Support.NONE:
            raise InvalidConfigurationError("an end support must be 'double', 'left' or 'right'")
        self.support = s

    def __call__(self, evaluation) -> str:
        got = getattr(evaluation, "support", None)
        if not got:
            return f"no support reported (the task ends in {self.support})"
        if Support.parse(got[0]) is not self.support:
            return f"wrong support: {got[0]} (the task ends in {self.support})"
        return "ok"

    def __repr__(self) -> str:
        return f"EndSupport({self.support.value!r})"


__all__ = ["Support", "SIDES", "BySide", "SupportThresholds", "SUPPORT", "EndSupport"]
