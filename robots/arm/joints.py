"""The arm's joint names (no NumPy, no MuJoCo: the registry reads them)."""

JOINTS = tuple(f"joint{i}" for i in range(1, 8))
"""The actuated joints in actuator (= qpos) order; all of them are planned."""

__all__ = ["JOINTS"]
