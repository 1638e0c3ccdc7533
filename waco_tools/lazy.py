"""Lazy package exports (PEP 562): a package names what it re-exports without importing it.

``import waco_tools.replay.prefetch`` then imports only that module's own dependencies, not
everything the package ``__init__`` re-exports (the replay's reader process starts in 0.8 s
instead of 2.2 s, which it would spend importing gtsam and scipy.stats).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_getattr(package: str, exports: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package``: ``exports`` maps each name to the submodule
    (relative to the package) that defines it, imported on first access."""

    def getattr_(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    return getattr_
