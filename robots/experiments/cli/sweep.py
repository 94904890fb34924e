"""`mrrt sweep`: a grid of planner settings over tasks, on the sweep runner. Its arguments and handler live beside the experiment, in
:mod:`robots.experiments.sweep`, imported only when this subcommand is named."""

from __future__ import annotations

from .base import register_elsewhere

MODULE = "robots.experiments.sweep"
HELP = "a grid of planner settings over tasks, on the sweep runner"


def register(sub, load: bool = False) -> list:
    """Add ``mrrt sweep`` to ``sub`` (importing its module only with ``load``); returns its
    leaf parsers."""
    return register_elsewhere(sub, "sweep", MODULE, HELP, load)
