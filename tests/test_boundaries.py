"""Package boundaries: torchmanifold stands alone, and every exported name exists."""

import importlib
import subprocess
import sys

import pytest

BLOCK = """
import sys
for name in {blocked!r}:
    sys.modules[name] = None
import {package}
print("ok")
"""


@pytest.mark.parametrize(
    "package, blocked",
    [
        ("torchmanifold", ["mujoco", "pytorch_kinematics", "planners", "robots"]),
        ("planners", ["mujoco", "pytorch_kinematics", "robots"]),
    ],
)
def test_imports_with_higher_packages_blocked(package, blocked):
    out = subprocess.run(
        [sys.executable, "-c", BLOCK.format(blocked=blocked, package=package)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


@pytest.mark.parametrize("package", ["torchmanifold", "planners", "robots"])
def test_all_names_exist(package):
    mod = importlib.import_module(package)
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert missing == []
