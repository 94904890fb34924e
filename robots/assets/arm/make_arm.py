"""Write arm.xml and scene.xml, a Panda-like 7-DoF arm on a table, from the published figures
(shared/specs/arm.md: Franka Emika Panda's modified DH table, joint limits and speeds).

Each link's body frame is the modified-DH (Craig) frame of its joint:
T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i), which as an MJCF body is
``pos = (a, -d sin(alpha), d cos(alpha))``, ``quat = (cos(alpha/2), sin(alpha/2), 0, 0)`` and a
hinge about the body's z axis at its origin. Collision shapes are our own capsules. Run from
anywhere: python robots/assets/arm/make_arm.py
"""

from __future__ import annotations

import math
from pathlib import Path

PI = math.pi

# modified DH (a_{i-1} [m], d_i [m], alpha_{i-1} [rad]) of joints 1-7 and the flange (arm.md)
DH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -PI / 2),
    (0.0, 0.316, PI / 2),
    (0.0825, 0.0, PI / 2),
    (-0.0825, 0.384, -PI / 2),
    (0.0, 0.0, PI / 2),
    (0.088, 0.0, PI / 2),
)
FLANGE = (0.0, 0.107, 0.0)
TOOL_LENGTH = 0.10  # [m] tool (cup, wiping pad) beyond the flange along its z axis (arm.md)
TOOL_RADIUS = 0.03  # [m]
PAD_HALF = 0.005  # [m] half thickness of the flat box pad that ends the tool (box-box contacts
# with the table are face contacts; the tool site is the pad's outer face centre)

# joint limits [rad] and speed limits [rad/s] (arm.md)
LIMITS = (
    (-2.8973, 2.8973, 2.175),
    (-1.7628, 1.7628, 2.175),
    (-2.8973, 2.8973, 2.175),
    (-3.0718, -0.0698, 2.175),
    (-2.8973, 2.8973, 2.61),
    (-0.0175, 3.7525, 2.61),
    (-2.8973, 2.8973, 2.61),
)
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)  # arm.md's home pose [rad]

# link masses [kg], in arm.md's ranges (links 1-4: 2.7-4.97, links 5-7: 1.2-3.5; 18.6 kg in all);
# the inertia follows from the capsules (inertiafromgeom)
MASS = (4.97, 2.7, 3.23, 3.59, 1.23, 1.67, 0.9)  # link 7: 0.9 + the tool 0.3

# servos: Menagerie's Panda gains (kp [N m/rad], kv [N m s/rad]) and Franka's torque limits [N m]
SERVO = ((4500, 450, 87),) * 4 + ((2000, 200, 12),) * 3

# collision capsules per link in its DH frame: (name suffix, fromto (6), radius [m]); the first
# carries the link's mass. The shapes leave a gap at every joint, so that links two apart only
# touch where the real arm folds onto itself (tests/robots/test_arm.py: none at home).
CAPSULES = (
    (("", (0, 0, -0.19, 0, 0, -0.01), 0.06),),  # link1: the column above the base
    (("", (0, 0, 0, 0, -0.19, 0), 0.06),),  # link2: lower upper arm (along -y of its frame)
    (("", (0, 0, -0.11, 0, 0, -0.02), 0.055),),  # link3: upper upper arm, to the elbow
    (("", (0, 0, -0.055, 0, 0, 0.055), 0.055),),  # link4: elbow housing, along joint 4
    (("", (0, 0, -0.29, 0, 0, -0.1), 0.045),),  # link5: forearm, elbow offset to wrist
    (
        ("", (0, 0, -0.05, 0, 0, 0.05), 0.05),  # link6: wrist housing along joint 6
        ("_b", (0, 0, 0, 0.07, 0, 0), 0.045),  # its arm toward joint 7
    ),
    (("", (0, 0, 0.01, 0, 0, 0.09), 0.04),),  # link7: to the flange
)

# the scene: table top at z = 0 (the arm's base on it), a box obstacle on the table [m]
TABLE = ((0.35, 0.0, -0.025), (0.6, 0.7, 0.025))  # centre, half sizes
OBSTACLE = ((0.55, 0.0, 0.06), (0.04, 0.04, 0.06))

JOINTS = tuple(f"joint{i}" for i in range(1, 8))


def f(v) -> str:
    """Exact decimal round trip (repr) of each float."""
    return " ".join(repr(float(x)) for x in v)


def body_frame(a: float, d: float, alpha: float) -> tuple[tuple, tuple]:
    """MJCF pos and quat of a modified-DH frame relative to its parent."""
    pos = (a, -d * math.sin(alpha), d * math.cos(alpha))
    quat = (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)
    return pos, quat


def link(i: int, inner: str, ind: str) -> str:
    a, d, alpha = DH[i]
    pos, quat = body_frame(a, d, alpha)
    lo, hi, _ = LIMITS[i]
    n = i + 1
    out = f'{ind}<body name="link{n}" pos="{f(pos)}" quat="{f(quat)}" gravcomp="1">\n'
    out += f'{ind}  <joint name="joint{n}" range="{lo} {hi}"/>\n'
    for k, (suffix, fromto, r) in enumerate(CAPSULES[i]):
        mass = f' mass="{MASS[i]}"' if k == 0 else ' mass="0"'
        out += f'{ind}  <geom name="link{n}{suffix}" fromto="{f(fromto)}" size="{r}"{mass}/>\n'
    return out + inner + f"{ind}</body>\n"


def flange(ind: str) -> str:
    pos, quat = body_frame(*FLANGE)
    tip = (pos[0], pos[1], pos[2] + TOOL_LENGTH)
    top = (tip[0], tip[1], tip[2] - 2 * PAD_HALF)
    mid = (tip[0], tip[1], tip[2] - PAD_HALF)
    return (
        f'{ind}<site name="flange" pos="{f(pos)}" quat="{f(quat)}"/>\n'
        f'{ind}<geom name="tool" type="cylinder" fromto="{f(pos)} {f(top)}" size="{TOOL_RADIUS}" '
        f'mass="0.25" rgba="0.9 0.5 0.2 1"/>\n'
        f'{ind}<geom name="pad" type="box" pos="{f(mid)}" quat="{f(quat)}" '
        f'size="{TOOL_RADIUS} {TOOL_RADIUS} {PAD_HALF}" mass="0.05" rgba="0.2 0.4 0.9 1"/>\n'
        f'{ind}<site name="tool" pos="{f(tip)}" quat="{f(quat)}"/>\n'
    )


def model_xml() -> str:
    inner = flange("      " + "  " * 7)
    for i in reversed(range(7)):
        inner = link(i, inner, "      " + "  " * i)
    acts = "".join(
        f'    <position name="actuator{n}" class="arm" joint="joint{n}" kp="{kp}" kv="{kv}" '
        f'forcerange="{-t} {t}"/>\n'
        for n, (kp, kv, t) in zip(range(1, 8), SERVO, strict=True)
    )
    return f"""<!-- A Panda-like 7-DoF arm for MuJoCo, generated by make_arm.py from the published
     modified-DH table and limits. Capsules only. See README.md for provenance and choices. -->
<mujoco model="arm">
  <compiler angle="radian" autolimits="true" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <default class="arm">
      <joint axis="0 0 1" armature="0.1" damping="1"/>
      <position inheritrange="1"/>
      <geom type="capsule" contype="1" conaffinity="1" condim="3" rgba="0.9 0.9 0.92 1"/>
      <site group="4" size="0.01"/>
    </default>
  </default>
  <worldbody>
    <body name="link0" childclass="arm">
      <geom name="link0" type="cylinder" fromto="0 0 0 0 0 0.14" size="0.08" mass="4"/>
{inner}    </body>
  </worldbody>
  <contact>
    <!-- the fixed base and link 1 nest at joint 1 (MuJoCo only excludes parent and child
         where the parent moves) -->
    <exclude body1="link0" body2="link1"/>
  </contact>
  <actuator>
{acts}  </actuator>
  <keyframe>
    <key name="home" qpos="{f(HOME)}" ctrl="{f(HOME)}"/>
  </keyframe>
</mujoco>
"""


def scene_xml() -> str:
    (tc, ts), (oc, os_) = TABLE, OBSTACLE
    return f"""<!-- The arm on a table with a box obstacle, generated by make_arm.py. -->
<mujoco model="arm scene">
  <include file="arm.xml"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="160" elevation="-25" offwidth="1280" offheight="960"/>
  </visual>
  <worldbody>
    <light pos="0.3 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="table" type="box" pos="{f(tc)}" size="{f(ts)}" rgba="0.55 0.42 0.3 1"/>
    <geom name="obstacle" type="box" pos="{f(oc)}" size="{f(os_)}" rgba="0.8 0.2 0.2 1"/>
  </worldbody>
</mujoco>
"""


def main() -> None:
    here = Path(__file__).parent
    (here / "arm.xml").write_text(model_xml())
    (here / "scene.xml").write_text(scene_xml())


if __name__ == "__main__":
    main()
