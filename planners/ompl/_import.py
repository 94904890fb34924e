"""Import OMPL's Python bindings on first use, with an error that names the optional extra."""

from __future__ import annotations

import importlib
from types import SimpleNamespace

from ..exceptions import PlannerError

EXTRA_HINT = "pip install 'manifold-rrt[ompl]' (the `ompl` package from PyPI)"


class OMPLUnavailableError(PlannerError, ImportError):
    """An OMPL planner was requested but OMPL's Python bindings are not installed."""


def ompl_modules(what: str = "an OMPL planner") -> SimpleNamespace:
    """OMPL's ``base``, ``geometric`` and ``util`` modules (as ``ob``, ``og``, ``ou``).

    Args:
        what: what needs OMPL, for the error message (e.g. "planner 'ompl-rrt'").

    Raises:
        OMPLUnavailableError: the ``ompl`` package is missing or broken.
    """
    try:
        ob = importlib.import_module("ompl.base")
        og = importlib.import_module("ompl.geometric")
        ou = importlib.import_module("ompl.util")
    except ImportError as e:
        raise OMPLUnavailableError(
            f"{what} needs the optional extra [ompl], which is not installed here ({e}); "
            f"install it with {EXTRA_HINT}"
        ) from None
    return SimpleNamespace(ob=ob, og=og, ou=ou)


def ompl_available() -> bool:
    """Whether OMPL's Python bindings import here."""
    try:
        ompl_modules()
    except OMPLUnavailableError:
        return False
    return True


def ompl_version() -> str | None:
    """The installed ``ompl`` distribution's version, or None."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ompl")
    except PackageNotFoundError:
        return None
