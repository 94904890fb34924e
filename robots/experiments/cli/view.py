"""`mrrt view`: a local web page: watch executed motions and trees, drag a target to plan. Its arguments and handler live beside the experiment, in
:mod:`robots.viewer.cli`, imported only when this subcommand is named."""

from __future__ import annotations

from .base import register_elsewhere

MODULE = "robots.viewer.cli"
HELP = "a local web page: watch executed motions and trees, drag a target to plan"


def register(sub, load: bool = False) -> list:
    """Add ``mrrt view`` to ``sub`` (importing its module only with ``load``); returns its
    leaf parsers."""
    return register_elsewhere(sub, "view", MODULE, HELP, load)
