"""Compatibility re-export: kinematics lives in :mod:`robots.sim.kinematics`.

``SOLE_HALF`` is the KHR-2HV's sole half length and width [m], read from its MJCF; new code
reads ``Robot.sole_half`` of the robot it has.
"""

import mujoco

from .khr2hv import MODEL_XML
from .sim.kinematics import Kinematics

_m = mujoco.MjModel.from_xml_path(str(MODEL_XML))
SOLE_HALF = tuple(float(v) for v in _m.geom("l_sole_g").size[:2])
del _m

__all__ = ["Kinematics", "SOLE_HALF"]
