"""The KHR-2HV humanoid: its MJCF paths, joint map, planning joints, standing pose and servo
constants, as a :class:`robots.sim.Robot`."""

from __future__ import annotations

from pathlib import Path

from ..sim import FootSpec, PlacementResult, Robot, RobotSpec
from ..sim.support import Support
from .joints import JOINTS, PLANNING_JOINTS

ASSETS = Path(__file__).resolve().parents[1] / "assets" / "khr2hv"
"""The KHR-2HV asset folder (menagerie layout: khr2hv.xml, scene.xml, README.md, LICENSE and
the generator make_khr2hv.py)."""
MODEL_XML = ASSETS / "khr2hv.xml"
"""The robot alone (no floor): masses, joints, actuators, sensors, ``home`` and ``stand`` keys."""
SCENE_XML = ASSETS / "scene.xml"
"""The robot on a floor, with the foot-floor contact sensors the rollout needs: what
:func:`load` loads."""

MAX_SPEED = 7.48  # [rad/s], 60 deg / 0.14 s, the KRS-788HV rating of the Webots model
P_GAIN = 10.0  # [1/s], Webots' default controlP; kp / kv of the MJCF's position actuators



def spec(scene: Path | str = SCENE_XML) -> RobotSpec:
    """The names :class:`robots.sim.Robot` needs in the KHR-2HV MJCF (``scene`` may be a
    modified copy with the same names)."""
    return RobotSpec(
        scene=scene,
        planning_joints=PLANNING_JOINTS,
        left=FootSpec("l_sole", "l_sole_g", "l_touch", "l_foot_floor"),
        right=FootSpec("r_sole", "r_sole_g", "r_touch", "r_foot_floor"),
        root_body="torso",
        gyro="gyro",
        up_axis="torso_zaxis",
        self_contact="self_contact",
        robot_floor="robot_floor",
        max_speed=MAX_SPEED,
        stand_key="stand",
    )


def leg_pose(
    hip_flex: float,
    knee_flex: float,
    hip_roll: float = 0.0,
    side="l",
    ankle_extra: float = 0.0,
) -> list[float]:
    """One leg's 5 joint values from anatomical angles, with the foot kept parallel to the torso.

    The model keeps the Webots axes, whose pitch signs mirror between legs: for the left leg
    hip flexion is +, knee flexion -, and the foot stays flat when ankle = hip + knee; the right
    leg has the opposite pitch signs. A foot stays flat in roll when ankle roll = -hip roll.

    Args:
        hip_flex: hip flexion (thigh forward) [rad].
        knee_flex: knee flexion (>= 0) [rad].
        hip_roll: hip roll (Webots axis -x, + tilts the leg toward -y) [rad].
        side: ``Support.LEFT``/``RIGHT`` or "l"/"r".
        ankle_extra: extra ankle pitch beyond flat (+ toes up, anatomically) [rad].

    Returns:
        [hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll].
    """
    s = 1.0 if Support.side(side) is Support.LEFT else -1.0
    hip, knee = s * hip_flex, -s * knee_flex
    return [hip_roll, hip, knee, hip + knee + s * ankle_extra, -hip_roll]


class Humanoid(Robot):
    """The KHR-2HV in its scene: a :class:`robots.sim.Robot` built from :func:`spec`.

    ``stand`` (a slight crouch with the legs abducted 0.06 rad: the published soles are only
    5 mm apart at q = 0, so any weight shift would bring them together) is the MJCF's ``stand``
    keyframe, which ``make_khr2hv.py`` writes from :func:`leg_pose` (0.35, 0.7, -+0.06).
    """

    def __init__(self, scene: Path | str = SCENE_XML) -> None:
        super().__init__(spec(scene))


def load() -> Humanoid:
    """The KHR-2HV humanoid in its scene (floor, light, foot-floor contact sensors)."""
    return Humanoid()


__all__ = [
    "ASSETS",
    "MODEL_XML",
    "SCENE_XML",
    "MAX_SPEED",
    "P_GAIN",
    "JOINTS",
    "PLANNING_JOINTS",
    "spec",
    "leg_pose",
    "Humanoid",
    "PlacementResult",
    "load",
]
