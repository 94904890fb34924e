"""Write khr2hv.xml, the KHR-2HV MJCF, from the published link figures (shared/specs/khr2hv.md).

Primitive boxes only; frames, joint axes, anchors, masses, CoMs and inertias are the numbers of
the Webots model's tables (x forward, y left, z up; all link frames parallel at q = 0). The
right side mirrors y. Run from anywhere: python robots/assets/khr2hv/make_khr2hv.py
"""

from __future__ import annotations

from pathlib import Path

DEG = 3.141592653589793 / 180

# name: (mass, com, (ixx iyy izz), (ixy ixz iyz)) for the LEFT side / centre (right mirrors y).
INERTIA = {
    "torso": (
        0.52,
        (0.002944, 0, 0.038),
        (9.73016e-4, 9.94242e-4, 8.8622e-4),
        (-1.50411e-7, 1.38619e-4, -1.94996e-7),
    ),
    "head": (
        0.09,
        (0.0126, 0.0001, 0.0381),
        (1.3769e-5, 2.54171e-5, 1.82631e-5),
        (0, 3.6432e-7, 0),
    ),
    "hip": (
        0.01,
        (0.002342, 0.004949, -0.021901),
        (3.56787e-6, 3.55807e-6, 4.66035e-6),
        (-2.61591e-7, 4.93299e-7, 5.42561e-7),
    ),
    "thigh": (
        0.096,
        (3.7e-5, 0.008875, -0.020866),
        (5.57465e-5, 3.99267e-5, 2.44378e-5),
        (-8.39696e-8, 1.09262e-7, 1.78229e-6),
    ),
    "shank": (
        0.17,
        (0.007016, 0.00834, -0.03388),
        (1.30058e-4, 1.43687e-4, 5.31506e-5),
        (7.48218e-7, -1.76766e-6, 1.35974e-6),
    ),
    "ankle": (
        0.012,
        (0.00259, 0.004257, -0.019681),
        (5.11243e-6, 4.48398e-6, 5.61436e-6),
        (8.8618e-8, 2.99851e-7, -7.06933e-7),
    ),
    "foot": (
        0.09,
        (0.011881, 0.016436, -0.002142),
        (3.66769e-5, 4.9611e-5, 7.16245e-5),
        (1.69478e-7, 4.49318e-7, -1.90379e-6),
    ),
    "shoulder": (
        0.01,
        (-0.008527, 0.006719, 0.00034),
        (1.0658e-6, 4.2864e-6, 4.70437e-6),
        (2.8544e-7, 3.04706e-8, -1.07954e-8),
    ),
    "uarm": (
        0.059,
        (-0.007386, 4e-5, -0.021023),
        (2.43977e-5, 3.34066e-5, 1.43276e-5),
        (5.47598e-8, -1.82113e-6, 7.39883e-8),
    ),
    "farm": (
        0.06,
        (-0.005644, 0.000663, -0.017259),
        (2.05986e-5, 2.42223e-5, 9.66478e-6),
        (-9.71938e-8, 1.2928e-6, 1.0114e-6),
    ),
}

# (centre, full size) collision boxes per link, left side; Webots bounding boxes (full extents).
BOXES = {
    "torso": [
        ((0.0062, 0, 0.0196), (0.0585, 0.071, 0.039271)),
        ((-0.039, 0, 0.0687), (0.0441, 0.098678, 0.060803)),
        ((0.0309, 0, 0.065), (0.030907, 0.0991, 0.058842)),
        ((0.0014, 0, 0.0688), (0.0381, 0.1166, 0.053626)),
    ],
    "head": [((0.0104, 0.0001, 0.0399), (0.044, 0.021, 0.0368))],
    "thigh": [
        ((0, 0.0065, -0.0092), (0.024, 0.0378, 0.0445)),
        ((0, 0.0061, -0.0367), (0.024, 0.054, 0.01147)),
    ],
    "shank": [((0.0094, 0.0065, -0.0295), (0.047836, 0.0368, 0.086942))],
    "uarm": [
        ((-0.0065, 0, -0.01), (0.0368, 0.024, 0.044)),
        ((-0.0061, 0, -0.038), (0.054, 0.024, 0.009804)),
    ],
    "farm": [
        ((-0.0065, 0, -0.0107), (0.0368, 0.024, 0.0455)),
        ((-0.0024, 0, -0.0369), (0.0289, 0.024, 0.0072)),
    ],
}
SOLE = ((0.0128, 0.01, -0.0125), (0.100, 0.061, 0.007811))  # sole plate; bottom at z = -0.0164
FOOT_BLOCK = ((0.0116, 0.01, 0.001006), (0.056, 0.0404, 0.023))
HIP_VIS = ((0.0003, 0, -0.0207), (0.054, 0.018, 0.008099))
ANKLE_VIS = ((0.0046, 0, -0.0228), (0.051, 0.017324, 0.007241))
SHOULDER_VIS = ((-0.0061, 0.0009, 0.0002), (0.054, 0.007684, 0.022))

# joint: (body, parent, anchor in parent (left), axis (left), axis (right), range left [deg])
LEG = [
    ("hip_roll", "hip", (0, 0.023, 0.014), (-1, 0, 0), (-1, 0, 0), (-30, 30)),
    ("hip_pitch", "thigh", (0.0064, 0, -0.045), (0, -1, 0), (0, 1, 0), (-90, 90)),
    ("knee", "shank", (0, 0, -0.059), (0, -1, 0), (0, 1, 0), (-120, 5)),
    ("ankle_pitch", "ankle", (0, 0, -0.0583), (0, 1, 0), (0, -1, 0), (-90, 90)),
    ("ankle_roll", "foot", (-0.0064, 0, -0.0442), (-1, 0, 0), (-1, 0, 0), (-30, 30)),
]
ARM = [
    ("shoulder_pitch", "shoulder", (0, 0.0606, 0.08), (0, -1, 0), (0, 1, 0), (-90, 90)),
    ("shoulder_roll", "uarm", (0, 0.0217, 0), (1, 0, 0), (1, 0, 0), (-90, 90)),
    ("elbow", "farm", (0, 0, -0.0593), (1, 0, 0), (1, 0, 0), (-90, 90)),
]
# mirrored joints whose left range is asymmetric flip it on the right (knee: [-5, 120])


def f(v) -> str:
    return " ".join(f"{x:.7g}" for x in v)


def mirror(v, side: str):
    return v if side == "l" else (v[0], -v[1], v[2])


def mirror_products(p, side: str):
    ixy, ixz, iyz = p
    return p if side == "l" else (-ixy, ixz, -iyz)


def inertial(key: str, side: str, ind: str) -> str:
    m, c, diag, off = INERTIA[key]
    return (
        f'{ind}<inertial pos="{f(mirror(c, side))}" mass="{m}" '
        f'fullinertia="{f(diag)} {f(mirror_products(off, side))}"/>\n'
    )


def boxes(key: str, side: str, ind: str, extra=(), cls: str | None = None) -> str:
    out = ""
    items = [
        (f"{side}_{key}_g{i}" if side else f"{key}_g{i}", c, s)
        for i, (c, s) in enumerate(BOXES.get(key, []))
    ]
    items += list(extra)
    for name, c, s in items:
        klass = f' class="{cls}"' if cls else ""
        out += f'{ind}<geom name="{name}" type="box" pos="{f(mirror(c, side))}" size="{f([x / 2 for x in s])}"{klass}/>\n'
    return out


def joint(side: str, name: str, axis, rng, ind: str) -> str:
    lo, hi = rng
    if side == "r" and name == "knee":
        lo, hi = -hi, -lo
    return f'{ind}<joint name="{side}_{name}" axis="{f(axis)}" range="{lo * DEG:.6f} {hi * DEG:.6f}"/>\n'


VISUAL_ONLY = {"hip": HIP_VIS, "ankle": ANKLE_VIS, "shoulder": SHOULDER_VIS}  # servo brackets
SOLE_CENTRE = (0.0128, 0.01, -0.0164)


def body_geoms(body: str, side: str, ind: str) -> str:
    """Geoms (and, for a foot, sites) of one link."""
    if body in VISUAL_ONLY:
        return boxes(body, side, ind, [(f"{side}_{body}_v", *VISUAL_ONLY[body])], cls="visual")
    if body != "foot":
        return boxes(body, side, ind)
    out = boxes(
        "foot", side, ind, [(f"{side}_sole_g", *SOLE), (f"{side}_foot_block_g", *FOOT_BLOCK)]
    )
    pos = f(mirror(SOLE_CENTRE, side))
    out += f'{ind}<site name="{side}_sole" pos="{pos}" size="0.004"/>\n'
    out += f'{ind}<site name="{side}_touch" type="box" pos="{pos}" size="0.052 0.0325 0.006" rgba="0 1 0 0.1"/>\n'
    return out


def chain(side: str, joints) -> str:
    """A serial chain of bodies (leg or arm) hanging from the torso."""
    ind, out, close = "      ", "", ""
    for jn, body, anchor, axl, axr, rng in joints:
        out += f'{ind}<body name="{side}_{body}" pos="{f(mirror(anchor, side))}">\n'
        ind2 = ind + "  "
        out += joint(side, jn, axl if side == "l" else axr, rng, ind2)
        out += inertial(body, side, ind2)
        out += body_geoms(body, side, ind2)
        close = f"{ind}</body>\n" + close
        ind = ind2
    return out + close


JOINTS = (
    [f"{s}_{j[0]}" for s in "lr" for j in LEG]
    + [f"{s}_{j[0]}" for s in "lr" for j in ARM]
    + ["head_yaw"]
)


def leg_pose(hip_flex: float, knee_flex: float, hip_roll: float, side: str) -> list[float]:
    """One leg's joints with the foot parallel to the torso (robots.khr2hv.leg_pose)."""
    s = 1.0 if side == "l" else -1.0
    hip, knee = s * hip_flex, -s * knee_flex
    return [hip_roll, hip, knee, hip + knee, -hip_roll]


# the standing pose: a slight crouch, legs abducted 0.06 rad (the soles are 5 mm apart at q = 0)
STAND = leg_pose(0.35, 0.7, -0.06, "l") + leg_pose(0.35, 0.7, 0.06, "r") + [0.0] * 7
# the torso placed with the left sole flat at the origin (Robot.place_on_foot(stand, "l"))
STAND_BASE = (-0.01304003, -0.04495613, 0.2014296, 1, 0, 0, 0)


def r(v) -> str:
    """Exact decimal round trip (repr) of each float."""
    return " ".join(repr(float(x)) for x in v)


def model_xml() -> str:
    torso = inertial("torso", "l", "      ") + boxes("torso", "", "      ")
    head = (
        '      <body name="head" pos="0.008 0 0.0802">\n'
        f'        <joint name="head_yaw" axis="0 0 -1" range="{-75 * DEG:.6f} {75 * DEG:.6f}"/>\n'
        + inertial("head", "l", "        ")
        + boxes("head", "", "        ")
        + "      </body>\n"
    )
    acts = "".join(f'    <position name="{j}" joint="{j}" class="khr2hv"/>\n' for j in JOINTS)
    excl = "".join(
        f'    <exclude body1="torso" body2="{s}_thigh"/>\n    <exclude body1="{s}_shank" body2="{s}_foot"/>\n'
        for s in "lr"
    )
    return f"""<!-- KHR-2HV humanoid for MuJoCo, generated by make_khr2hv.py from published link figures.
     Primitive boxes only. See README.md for provenance and modelling choices. -->
<mujoco model="khr2hv">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" cone="elliptic"/>
  <default>
    <default class="khr2hv">
      <joint armature="0.002" damping="0.02" frictionloss="0.01"/>
      <position kp="20" kv="2" forcerange="-2 2" inheritrange="1"/>
      <geom type="box" contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001" solref="0.01 1" rgba="0.75 0.75 0.8 1"/>
      <site group="4"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1" rgba="0.3 0.3 0.35 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 0.2094" childclass="khr2hv">
      <freejoint name="root"/>
      <site name="imu" pos="0 0 0" size="0.005"/>
{torso}{chain("l", LEG)}{chain("r", LEG)}{chain("l", ARM)}{chain("r", ARM)}{head}    </body>
  </worldbody>
  <contact>
{excl}  </contact>
  <actuator>
{acts}  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="acc" site="imu"/>
    <framezaxis name="torso_zaxis" objtype="xbody" objname="torso"/>
    <framequat name="torso_quat" objtype="xbody" objname="torso"/>
    <touch name="l_touch" site="l_touch"/>
    <touch name="r_touch" site="r_touch"/>
    <subtreecom name="com" body="torso"/>
    <contact name="self_contact" subtree1="torso" subtree2="torso" data="found"/>
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0.2094 1 0 0 0 {" ".join(["0"] * len(JOINTS))}" ctrl="{" ".join(["0"] * len(JOINTS))}"/>
    <key name="stand" qpos="{f(STAND_BASE)} {r(STAND)}" ctrl="{r(STAND)}"/>
  </keyframe>
</mujoco>
"""


SCENE = """<!-- Floor, light and floor-contact sensors around the KHR-2HV. -->
<mujoco model="khr2hv scene">
  <include file="khr2hv.xml"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <texture type="2d" name="grid" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="grid" condim="3" friction="1 0.005 0.0001" solref="0.01 1" rgba="0.75 0.75 0.8 1"/>
  </worldbody>
  <sensor>
    <contact name="l_foot_floor" geom1="l_sole_g" geom2="floor" data="found force" reduce="netforce"/>
    <contact name="r_foot_floor" geom1="r_sole_g" geom2="floor" data="found force" reduce="netforce"/>
    <contact name="robot_floor" subtree1="torso" geom2="floor" data="found"/>
  </sensor>
</mujoco>
"""


def main() -> None:
    here = Path(__file__).parent
    (here / "khr2hv.xml").write_text(model_xml())
    (here / "scene.xml").write_text(SCENE)


if __name__ == "__main__":
    main()
