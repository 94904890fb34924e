"""The KHR-2HV's joint map as plain names (no NumPy, no MuJoCo: the registry reads them)."""

# the actuated joints in qpos (= actuator) order
JOINTS = (
    "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
    "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",
    "l_shoulder_pitch", "l_shoulder_roll", "l_elbow",
    "r_shoulder_pitch", "r_shoulder_roll", "r_elbow", "head_yaw",
)  # fmt: skip
PLANNING_JOINTS = JOINTS[:10]  # the legs

__all__ = ["JOINTS", "PLANNING_JOINTS"]
