"""The browser viewer of ``mrrt view`` (the ``[viewer]`` extra: viser): a robot's MJCF geoms
in 3-D, executed motions played from the physics, the planning tree in a learned manifold's
chart, and a draggable target that plans and executes a new motion on release.

Names are imported on first use, so ``mrrt view --help`` loads neither torch, MuJoCo nor viser;
starting a :class:`Viewer` needs viser. Nothing here names a particular robot: it works on any
registered robot (:mod:`robots.registry`): a floating base with two feet (a
:class:`robots.sim.Robot`) through ``robots.sim``, a fixed-base robot through its driver.
"""

from torchmanifold._lazy import lazy_namespace

_NAMES = {
    "Viewer": "viewer",
    "Motion": "viewer",
    "RecordedMotion": "viewer",
    "check_port_free": "viewer",
    "ViewerConfig": "config",
    "ReleaseOutcome": "config",
    "PLANNER_NAMES": "config",
    "Opened": "files",
    "RobotGeoms": "geoms",
    "ChartView": "tree",
    "Expansions": "tree",
    "RecordingEvaluator": "tree",
    "HeadlessBrowser": "browser",
    "BrowserUnavailable": "browser",
}

__all__ = sorted(_NAMES)


__getattr__, __dir__ = lazy_namespace(__name__, globals(), _NAMES)
