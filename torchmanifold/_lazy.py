"""Lazy package namespaces (PEP 562): a package's public names are imported from their modules
on first use, so importing the package itself loads neither torch nor NumPy."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def lazy_namespace(
    package: str,
    namespace: dict[str, Any],
    names: Mapping[str, str],
    submodules: Sequence[str] = (),
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package whose ``names`` (public name -> module,
    relative to the package) and ``submodules`` load on first access.

    Args:
        package: the package's ``__name__``.
        namespace: its ``globals()``: a loaded name is cached there, so it loads once.
        names: public name -> the submodule that defines it.
        submodules: submodules reachable as attributes of the package.
    """

    def __getattr__(name: str) -> Any:
        if name in names:
            value = getattr(importlib.import_module(f".{names[name]}", package), name)
        elif name in submodules:
            value = importlib.import_module(f".{name}", package)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *names, *submodules})

    return __getattr__, __dir__
