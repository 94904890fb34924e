"""Library code changes nothing process-wide on import or use: ``import robots`` loads no robot,
planner or heavy dependency, and no library function picks matplotlib's backend (only the
command line, in :mod:`robots.experiments.cli`, may)."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[2]
LAZY = ("torch", "mujoco", "numba", "matplotlib", "planners", "robots.khr2hv", "robots.sim")


def test_import_robots_loads_no_robot_planner_or_heavy_package():
    code = f"import sys, robots; print(sorted(n for n in {LAZY!r} if n in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_no_library_function_switches_the_matplotlib_backend():
    cli = ROOT / "robots" / "experiments" / "cli"
    hits = [
        f"{src.relative_to(ROOT)}:{i}"
        for pkg in ("torchmanifold", "planners", "robots")
        for src in sorted((ROOT / pkg).rglob("*.py"))
        if cli not in src.parents
        for i, line in enumerate(src.read_text().splitlines(), 1)
        if re.search(r"\b(matplotlib|mpl|plt)\.(use|switch_backend)\(", line)
    ]
    assert hits == []
