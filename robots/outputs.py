"""Where the project may write: never inside its own installed packages.

Every command's output (a result set, a model, a path, a trajectory, a plot) goes through
:func:`check_outside_packages` before any work, so that ``--out`` or ``-o`` pointing into the
installed ``torchmanifold``, ``planners`` or ``robots`` tree is refused instead of overwriting
shipped files. The one exception is regenerating the shipped demonstrations in a source checkout
(:func:`is_source_checkout`), which ``mrrt demos generate`` asks for explicitly.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

PACKAGES = ("torchmanifold", "planners", "robots")


def package_roots() -> list[Path]:
    """The folders of the project's installed packages (found without importing them)."""
    roots = []
    for name in PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            roots.extend(Path(p).resolve() for p in spec.submodule_search_locations)
    return roots


def _resolved(path: str | os.PathLike) -> Path:
    """``path`` made absolute with its existing part's symlinks resolved."""
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


def package_containing(path: str | os.PathLike) -> Path | None:
    """The installed package folder that holds ``path`` (or is it), or None."""
    p = _resolved(path)
    for root in package_roots():
        if p == root or p.is_relative_to(root):
            return root
    return None


def is_source_checkout() -> bool:
    """Whether the packages run from a source checkout (``pyproject.toml`` beside them)."""
    roots = package_roots()
    return bool(roots) and all((r.parent / "pyproject.toml").is_file() for r in roots)


def check_outside_packages(path: str | os.PathLike, what: str = "output") -> None:
    """Refuse an output path inside the installed packages.

    Raises:
        ValueError: naming the path and the package folder.
    """
    root = package_containing(path)
    if root is not None:
        raise ValueError(
            f"{what} {os.fspath(path)!r} is inside the installed package {root}; "
            "write it somewhere else"
        )
