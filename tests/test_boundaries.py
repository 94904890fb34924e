"""Package boundaries: torchmanifold stands alone, robots.sim knows no particular robot, and
every exported name exists."""

import importlib
import re
import subprocess
import sys
from pathlib import Path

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


SIM_ALONE = """
import sys, types
import robots.exceptions  # noqa: the package's __init__ (which imports the KHR-2HV) runs first
pkg = types.ModuleType("robots")
pkg.__path__ = [{path!r}]
for name in list(sys.modules):
    if name == "robots" or name.startswith("robots."):
        del sys.modules[name]
sys.modules["robots"] = pkg
for name in ("robots.khr2hv", "robots.demonstrations", "robots.experiments",
             "robots.render", "planners", "torchmanifold"):
    sys.modules[name] = None
import robots.sim
robot_modules = sorted(n for n in sys.modules if n.startswith("robots.") and sys.modules[n])
print(robot_modules)
"""


def test_sim_imports_without_any_robot():
    """robots.sim imports with robots.khr2hv (and everything above sim) blocked."""
    path = str(Path(__file__).resolve().parents[1] / "robots")
    out = subprocess.run(
        [sys.executable, "-c", SIM_ALONE.format(path=path)], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    loaded = eval(out.stdout.strip())  # noqa: S307 (our own subprocess's list of names)
    assert all(n.startswith("robots.sim") or n == "robots.exceptions" for n in loaded), loaded


def test_sim_names_no_robot():
    """No KHR-2HV name, number or body appears in robots/sim: robots come in as a RobotSpec."""
    words = (
        r"khr|humanoid|webots|torso|hip|knee|ankle|shoulder|elbow|\bl_sole|\br_sole|7\.48"
        r"|(?<![\d.])1[07](?![\d.])"  # the KHR-2HV's 10 planning and 17 actuated joints
    )
    sim = Path(__file__).resolve().parents[1] / "robots" / "sim"
    hits = []
    for src in sorted(sim.glob("*.py")):
        for i, line in enumerate(src.read_text().splitlines(), 1):
            if re.search(words, line, re.IGNORECASE):
                hits.append(f"{src.name}:{i}: {line.strip()}")
    assert hits == []


@pytest.mark.parametrize("package", ["torchmanifold", "planners", "robots", "robots.sim"])
def test_all_names_exist(package):
    mod = importlib.import_module(package)
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert missing == []


ROBOT_NAMES = (
    r"khr|humanoid|\barm\b|\bpanda\b"
    r"|(?:from|import)\s+(?:robots)?\.+(?:khr2hv|arm)\b|robots\.(?:khr2hv|arm)\b"
)
"""A robot named in code: either robot's name, or an import of its package."""


def _robot_mentions(paths) -> list[str]:
    hits = []
    for src in paths:
        for i, line in enumerate(src.read_text().splitlines(), 1):
            if re.search(ROBOT_NAMES, line, re.IGNORECASE):
                hits.append(f"{src.parent.name}/{src.name}:{i}: {line.strip()}")
    return hits


def test_robot_agnostic_modules_name_no_robot():
    """The task-space goals, the experiments (trial core, Table 1, goals, sweep, report, CLI)
    and the registry name no robot: each task's robot comes from robots/data/robots.toml."""
    root = Path(__file__).resolve().parents[1] / "robots"
    paths = [root / "task_goals.py", root / "registry.py"]
    paths += sorted(root.glob("experiments/**/*.py"))
    assert _robot_mentions(paths) == []


def test_robot_names_pattern_catches_a_robot_import(tmp_path):
    """The check above can fail: an import of a robot's package is a hit."""
    (tmp_path / "a" / "b").mkdir(parents=True)
    src = tmp_path / "a" / "b" / "m.py"
    src.write_text("x = 1\nfrom ..khr2hv import load\nfrom ..robots_extra import y\n")
    assert [h.split(":")[1] for h in _robot_mentions([src])] == ["2"]


REGISTRY_LIGHT = """
import sys
from robots.registry import registry
r = registry()
print([r.driver(n).name for n in r.names] == list(r.names), "mujoco" in sys.modules,
      "numpy" in sys.modules)
"""


def test_registry_drivers_load_without_mujoco():
    """Every shipped driver imports (and names itself) without NumPy or MuJoCo, so the CLI's
    parser can list the robots' tasks."""
    out = subprocess.run(
        [sys.executable, "-c", REGISTRY_LIGHT], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "False", "False"]
