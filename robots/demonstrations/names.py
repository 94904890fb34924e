"""The shipped demonstrations' names and folders, without loading NumPy or MuJoCo (for the CLI's
parser)."""

from __future__ import annotations

from pathlib import Path

DATA_DIR = Path(__file__).parents[1] / "data" / "demonstrations"
FAMILY_DIR = DATA_DIR / "families"
PAPER_TASKS = ("step", "kick", "backstep")
"""The paper's three tasks (Table 1), the keys of :data:`robots.demonstrations.TASKS`."""
MOTION_NAMES = (*PAPER_TASKS, "walk")
"""Every shipped motion, the keys of :data:`robots.demonstrations.MOTIONS`."""


def shipped_names() -> list[str]:
    """Names of the shipped demonstration sets ("backstep", "kick", "step", "walk", ...)."""
    return sorted(p.stem for p in DATA_DIR.glob("*.json"))
