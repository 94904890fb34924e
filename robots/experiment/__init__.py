"""Compatibility alias: the experiments moved to :mod:`robots.experiments`
(``python -m robots.experiment`` still runs Table 1)."""

from ..experiments import *  # noqa: F403
from ..experiments import __all__  # noqa: F401
