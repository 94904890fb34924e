"""A new task from keyframes in a file (TOML or JSON): what ``mrrt demos record SPEC`` reads.

The file (TOML shown, read on Python >= 3.11; JSON, any other suffix, has the same keys)::

    name = "sidestep"                 # task name (letters, digits, _ and -)
    description = "left foot 2 cm out"
    joints = ["l_hip_roll", ...]      # optional: must be the robot's 10 planning joints
    duration = 0.62                   # recorded time [s]; samples = duration / 5 ms + 1
    end_support = "double"            # the support the motion ends in: double, left, right

    [perturbations]                   # optional; these are the defaults
    n = 2                             # perturbed instances besides the original
    sigma = 0.005                     # N(0, sigma^2) on every sole offset but the first [m]
    seed = 0

    [[keyframes]]                     # sole offsets from the standing pose, torso frame [m]
    time = 0.0                        # the first is the standing pose: time 0, zero offsets
    left = [0, 0, 0]                  # (x forward, y left, z up)
    right = [0, 0, 0]

    [[keyframes]]
    time = 0.16
    left = [0, 0.043, 0.012]
    right = [0, 0.043, 0.012]

The keyframes become a :class:`~robots.demonstrations.tasks.MotionSpec` and are recorded by the
shipped recorder (:func:`robots.demonstrations.generation.generate`: played through the
servos, every transition checked by the evaluator, the end support checked).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import RobotError
from .generation import N_PERTURBED, SIGMA
from .tasks import Keyframe, MotionSpec

SUPPORTS = ("double", "left", "right")
KEYS = {"name", "description", "joints", "duration", "end_support", "perturbations", "keyframes"}


class SpecError(RobotError):
    """A keyframe file that cannot be recorded; the message names the file and the field."""


@dataclass(frozen=True)
class RecordSpec:
    """A task to record.

    Attributes:
        motion: the keyframes, duration and end support.
        n_perturbed: perturbed instances besides the original.
        sigma: standard deviation of the keyframe noise [m].
        seed: seed of the noise.
    """

    motion: MotionSpec
    n_perturbed: int = N_PERTURBED
    sigma: float = SIGMA
    seed: int = 0


def _number(path, field: str, v, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise SpecError(f"{path}: {field} must be a finite number; got {v!r}")
    if positive and v <= 0:
        raise SpecError(f"{path}: {field} must be > 0; got {v!r}")
    return float(v)


def _offset(path, field: str, v) -> tuple[float, float, float]:
    if not isinstance(v, list | tuple) or len(v) != 3:
        raise SpecError(f"{path}: {field} must be [x, y, z] in metres; got {v!r}")
    return tuple(_number(path, f"{field}[{i}]", x) for i, x in enumerate(v))  # type: ignore[return-value]


def load_spec(path, planning_joints) -> RecordSpec:
    """Read and check a keyframe file (``.toml`` or ``.json``).

    Args:
        path: the file.
        planning_joints: the robot's planning joints (a ``joints`` entry must equal them).

    Raises:
        SpecError: unreadable, an unknown or missing key, or a bad value (named).
    """
    p = Path(path)
    toml = p.suffix.lower() == ".toml"
    if toml:
        try:
            import tomllib  # Python >= 3.11
        except ImportError:
            raise SpecError(
                f"{p}: TOML needs Python 3.11 or later; write the file as JSON"
            ) from None
    try:
        text = p.read_text(encoding="utf-8")
        doc = tomllib.loads(text) if toml else json.loads(text)
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise SpecError(f"{p}: cannot read a keyframe file (TOML or JSON): {e}") from None
    if not isinstance(doc, dict):
        raise SpecError(f"{p}: the top level must be a table of keys")
    unknown = sorted(set(doc) - KEYS)
    if unknown:
        raise SpecError(f"{p}: unknown keys {unknown}; known: {sorted(KEYS)}")
    for key in ("name", "duration", "end_support", "keyframes"):
        if key not in doc:
            raise SpecError(f"{p}: missing {key!r}")
    name = doc["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise SpecError(f"{p}: name must be letters, digits, _ or -; got {name!r}")
    if "joints" in doc and list(doc["joints"]) != list(planning_joints):
        raise SpecError(
            f"{p}: joints {doc['joints']!r} differ from the robot's planning joints "
            f"{list(planning_joints)}"
        )
    duration = _number(p, "duration", doc["duration"], positive=True)
    support = doc["end_support"]
    if support not in SUPPORTS:
        raise SpecError(f"{p}: end_support must be one of {SUPPORTS}; got {support!r}")
    kfs = doc["keyframes"]
    if not isinstance(kfs, list) or len(kfs) < 2:
        raise SpecError(f"{p}: keyframes must be a list of at least 2 tables")
    frames = []
    for i, k in enumerate(kfs):
        if not isinstance(k, dict) or set(k) != {"time", "left", "right"}:
            raise SpecError(f"{p}: keyframes[{i}] must have exactly time, left and right")
        t = _number(p, f"keyframes[{i}].time", k["time"])
        frames.append(Keyframe(t, _offset(p, f"keyframes[{i}].left", k["left"]),
                               _offset(p, f"keyframes[{i}].right", k["right"])))  # fmt: skip
    if frames[0].time != 0 or any(v != 0 for v in frames[0].left + frames[0].right):
        raise SpecError(f"{p}: keyframes[0] must be the standing pose: time 0, zero offsets")
    times = [f.time for f in frames]
    if any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise SpecError(f"{p}: keyframe times must increase; got {times}")
    if times[-1] > duration:
        raise SpecError(f"{p}: the last keyframe ({times[-1]} s) is after duration {duration} s")
    pert = doc.get("perturbations", {})
    if not isinstance(pert, dict) or set(pert) - {"n", "sigma", "seed"}:
        raise SpecError(f"{p}: perturbations takes n, sigma and seed; got {pert!r}")
    n = pert.get("n", N_PERTURBED)
    seed = pert.get("seed", 0)
    for field, v in (("perturbations.n", n), ("perturbations.seed", seed)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise SpecError(f"{p}: {field} must be an integer >= 0; got {v!r}")
    sigma = _number(p, "perturbations.sigma", pert.get("sigma", SIGMA), positive=True)
    desc = doc.get("description", "")
    motion = MotionSpec(name, tuple(frames), duration, support, None, str(desc))
    return RecordSpec(motion, n, sigma, seed)


__all__ = ["RecordSpec", "SpecError", "load_spec"]
