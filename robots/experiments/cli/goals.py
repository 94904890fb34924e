"""`mrrt goals`: the generalisation experiment: plan to held-out task-space targets. Its arguments and handler live beside the experiment, in
:mod:`robots.experiments.goals_cli`, imported only when this subcommand is named."""

from __future__ import annotations

from .base import register_elsewhere

MODULE = "robots.experiments.goals_cli"
HELP = "the generalisation experiment: plan to held-out task-space targets"


def register(sub, load: bool = False) -> list:
    """Add ``mrrt goals`` to ``sub`` (importing its module only with ``load``); returns its
    leaf parsers."""
    return register_elsewhere(sub, "goals", MODULE, HELP, load)
