"""lfd: robot learning of object-manipulation tasks from several human demonstrations.

The public names are stable: ``create``, ``available``, ``load_recordings``,
``TaskLibrary``, ``hookimpl``. ``import lfd`` is cheap: plugins and their heavy
dependencies load only when a stage needs them.
"""

from __future__ import annotations

from typing import Any

from lfd.hookspecs import hookimpl

__version__ = "0.1.0"
__all__ = ["create", "available", "load_recordings", "TaskLibrary", "hookimpl", "__version__"]


def create(slot: str, name: str, **params: Any) -> Any:
    """Build a configured stage object: ``lfd.create("dtw", "numba", cost="squared")``."""
    from lfd.plugins import create as _create

    return _create(slot, name, **params)


def available(slot: str) -> list[str]:
    """Names of the implementations of a slot: ``lfd.available("dtw")``."""
    from lfd.plugins import available as _available

    return _available(slot)


def load_recordings(path: Any) -> list[Any]:
    """The recordings in a file or folder, whatever source wrote them (MCAP, npy, csv, mat)."""
    from lfd.recordings import load_recordings as _load

    return _load(path)


def __getattr__(name: str) -> Any:
    if name == "TaskLibrary":
        from lfd.library import TaskLibrary

        return TaskLibrary
    raise AttributeError(f"module 'lfd' has no attribute {name!r}")
