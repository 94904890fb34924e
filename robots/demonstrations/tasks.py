"""The demonstrated motions as sole keyframes in the torso frame (`MotionSpec`, `MOTIONS`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Keyframe:
    """Sole targets at a time, as offsets from the standing pose's sole positions.

    Attributes:
        time: time of the keyframe from the start [s].
        left: (3,) left-sole offset in the torso frame [m] (x forward, y left, z up).
        right: (3,) right-sole offset [m].
    """

    time: float
    left: tuple[float, float, float]
    right: tuple[float, float, float]


@dataclass(frozen=True)
class MotionSpec:
    """A demonstrated motion as sole keyframes: what `record.play` turns into a trajectory.

    Attributes:
        name: "step", "kick", "backstep" or "walk".
        keyframes: sole keyframes; the first is the standing pose (zero offsets).
        duration: recorded time [s]; samples = duration / 5 ms + 1.
        end_support: support phase the motion must end in ("double", "left", "right").
        paper_length: the paper's demonstration length in samples (seed section 5.1), or None
            for a task the paper lacks (walk).
        description: what the motion does.
    """

    name: str
    keyframes: tuple[Keyframe, ...]
    duration: float
    end_support: str
    paper_length: int | None
    description: str


# Moving both soles +y in the torso frame moves the torso over the right foot (weight shift);
# the standing soles are at y = +-0.045 m. Moving both soles +z lowers the torso (DROP), which
# keeps a shifted leg in reach. Steps are 4 cm; lifts are commanded 3 cm (the servos lag, so
# the recorded foot rises about 1.5 to 2 cm).
SHIFT, DROP = 0.043, 0.012
STEP, LIFT = 0.04, 0.03

STEP_TASK = MotionSpec(
    name="step",
    keyframes=(
        Keyframe(0.00, (0, 0, 0), (0, 0, 0)),
        Keyframe(0.16, (0, SHIFT, DROP), (0, SHIFT, DROP)),
        Keyframe(0.26, (0, SHIFT, DROP + LIFT), (0, SHIFT, DROP)),
        Keyframe(0.38, (STEP, SHIFT, DROP + LIFT), (0, SHIFT, DROP)),
        Keyframe(0.47, (STEP, SHIFT, DROP), (0, SHIFT, DROP)),
        Keyframe(0.60, (STEP / 2, 0, DROP), (-STEP / 2, 0, DROP)),
    ),
    duration=0.62,
    end_support="double",
    paper_length=116,
    description="left step forward: weight onto the right foot, lift, swing 4 cm forward, put "
    "down, centre the torso; ends in double support with the left foot ahead",
)

KICK_TASK = MotionSpec(
    name="kick",
    keyframes=(
        Keyframe(0.00, (0, 0, 0), (0, 0, 0)),
        Keyframe(0.16, (0, SHIFT, DROP), (0, SHIFT, DROP)),
        Keyframe(0.26, (-0.01, SHIFT, DROP + 0.025), (0, SHIFT, DROP)),
        Keyframe(0.44, (0.06, SHIFT + 0.005, DROP + 0.045), (0, SHIFT, DROP)),
    ),
    duration=0.52,
    end_support="right",
    paper_length=98,
    description="left-leg kick: weight onto the right foot, lift and draw back, swing the foot "
    "6 cm forward and 4.5 cm up; ends balanced on the right foot with the left foot in the air",
)

BACKSTEP_TASK = MotionSpec(
    name="backstep",
    keyframes=(
        Keyframe(0.00, (0, 0, 0), (0, 0, 0)),
        Keyframe(0.16, (0, SHIFT, DROP), (0, SHIFT, DROP)),
        Keyframe(0.26, (0, SHIFT, DROP + LIFT), (0, SHIFT, DROP)),
        Keyframe(0.35, (-STEP, SHIFT, DROP + LIFT), (0, SHIFT, DROP)),
        Keyframe(0.41, (-STEP, SHIFT, DROP), (0, SHIFT, DROP)),
        Keyframe(0.48, (-STEP / 2, 0, DROP), (STEP / 2, 0, DROP)),
    ),
    duration=0.54,
    end_support="double",
    paper_length=96,
    description="left step backward: weight onto the right foot, lift, move 4 cm back, put "
    "down, centre the torso; ends in double support with the left foot behind",
)

# The walk: the step above, then its mirror image with the right leg. After the first step the
# left sole is STEP / 2 ahead of the torso and the right one STEP / 2 behind; the weight goes onto
# the left foot (both soles -y), the right foot lifts, swings WALK_SWING forward (it lands 2 cm
# ahead of the left one) and comes down, and the torso centres between the feet.
WALK_SWING = 0.06
_L, _R, _O = STEP / 2, -STEP / 2, 0.60
WALK_TASK = MotionSpec(
    name="walk",
    keyframes=STEP_TASK.keyframes
    + (
        Keyframe(_O + 0.16, (_L, -SHIFT, DROP), (_R, -SHIFT, DROP)),
        Keyframe(_O + 0.26, (_L, -SHIFT, DROP), (_R, -SHIFT, DROP + LIFT)),
        Keyframe(_O + 0.38, (_L, -SHIFT, DROP), (_R + WALK_SWING, -SHIFT, DROP + LIFT)),
        Keyframe(_O + 0.47, (_L, -SHIFT, DROP), (_R + WALK_SWING, -SHIFT, DROP)),
        Keyframe(_O + 0.60, (_L - WALK_SWING / 2, 0, DROP), (_R + WALK_SWING / 2, 0, DROP)),
    ),
    duration=1.24,
    end_support="double",
    paper_length=None,
    description="two steps: the left step forward, then the right foot lifts, swings 6 cm "
    "forward past the left one and is put down; ends in double support, the right foot 2 cm "
    "ahead",
)

TASKS = {t.name: t for t in (STEP_TASK, KICK_TASK, BACKSTEP_TASK)}
"""The paper's three tasks (Table 1)."""
MOTIONS = {**TASKS, WALK_TASK.name: WALK_TASK}
"""Every shipped motion: the paper's three and the long-horizon walk."""


def sole_offsets(
    task: MotionSpec, t: np.ndarray, keyframes: tuple[Keyframe, ...] | None = None
) -> np.ndarray:
    """Sole offsets at times t, smoothstep-interpolated between keyframes: (T,) -> (T, 2, 3)."""
    kf = keyframes or task.keyframes
    times = np.array([k.time for k in kf])
    vals = np.array([[k.left, k.right] for k in kf], dtype=float)  # (K, 2, 3)
    out = np.empty((len(t), 2, 3))
    for i, ti in enumerate(t):
        j = int(np.clip(np.searchsorted(times, ti, side="right") - 1, 0, len(kf) - 1))
        if j == len(kf) - 1:
            out[i] = vals[-1]
            continue
        s = (ti - times[j]) / (times[j + 1] - times[j])
        s = s * s * (3 - 2 * s)
        out[i] = vals[j] + s * (vals[j + 1] - vals[j])
    return out
