"""lfd: robot learning of object-manipulation tasks from several human demonstrations.

The public names are stable: ``create``, ``available``, ``load_recordings``,
``TaskLibrary``, ``hookimpl``, and for notebooks ``learn`` and ``reproduce``
(:mod:`lfd.api`). ``import lfd`` is cheap: plugins and their heavy dependencies
load only when a stage needs them.

Layout: the top-level modules are the plugin-author API (``types``, ``stages``,
``errors``, ``params``, ``hookspecs``, ``steps``, ``plugins``, ``checks``, ``quaternion``,
``geometry``) and the notebook's (``api``); below them ``maths/`` (pure numpy), ``learning/``,
``online/``, ``io/`` (files) and ``app/`` (the Hydra application: ``python -m lfd``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lfd._version import __version__
from lfd.hookspecs import hookimpl

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from lfd.api import LearnResult
    from lfd.io.library import TaskLibrary
    from lfd.types import ObjectObservation, Recording, Reproduction

__all__ = [
    "create",
    "available",
    "load_recordings",
    "learn",
    "reproduce",
    "LearnResult",
    "TaskLibrary",
    "hookimpl",
    "__version__",
]


def create(slot: str, name: str, **params: Any) -> Any:
    """Build a configured stage object: ``lfd.create("dtw", "numba", cost="squared")``."""
    from lfd.plugins import create as _create

    return _create(slot, name, **params)


def available(slot: str) -> list[str]:
    """Names of the implementations of a slot: ``lfd.available("dtw")``."""
    from lfd.plugins import available as _available

    return _available(slot)


def load_recordings(path: str | os.PathLike[str]) -> list[Recording]:
    """The recordings in a file or folder, whatever wrote them.

    ``.mcap`` files (lfd recordings or ROS 2 bags), or a folder holding some, are
    read by the ``mcap`` source with its default topics, in the store's order
    (``rec-000001-...`` first, then by name). Anything else (npy, csv, mat files or
    folders) goes to the ``files`` source.
    """
    path = _checked_path(Path(path))
    return _source_for(path, "mcap" if _has_mcap(path) else "files").load()


def learn(path: str | os.PathLike[str] | None = None, **options: Any) -> LearnResult:
    """Learn the demonstrations in ``path`` with the CLI's stages and options: ``lfd.learn(path, dtw="numba")``.

    See :func:`lfd.api.learn`; ``.reproduce(start=pose, arm=None)`` of the result gives an (n, 7) trajectory.
    """
    from lfd.api import learn as _learn

    return _learn(path, **options)


def reproduce(
    task: Any, scene: Sequence[ObjectObservation], adapt: bool = True, start: Mapping[str, Any] | None = None
) -> Reproduction:
    """A stored task (or ``lfd.learn``'s result) reproduced on a scene's objects: see :func:`lfd.api.reproduce`."""
    from lfd.api import reproduce as _reproduce

    return _reproduce(task, scene, adapt, start)


def _checked_path(path: Path) -> Path:
    """``path`` if it exists, else a :class:`~lfd.errors.DataError` that says so."""
    from lfd.errors import DataError

    if not path.exists():
        raise DataError(
            f"Cannot load recordings from {str(path)!r}: expected an existing file or folder, received a path "
            "that does not exist. Check the path (source.path / paths.recordings)."
        )
    return path


def _has_mcap(path: Path) -> bool:
    """Whether ``path`` is an MCAP file or a folder holding one (read by ``source=mcap``; else ``files``)."""
    from lfd.errors import DataError

    if path.is_file():
        has_mcap = path.suffix == ".mcap"
    elif path.is_dir():
        try:
            has_mcap = any(p.suffix == ".mcap" and not p.name.startswith(".") for p in path.iterdir())
        except OSError as exc:  # an unreadable folder
            raise DataError(
                f"Cannot load recordings from the folder {str(path)!r}: expected a folder lfd can list, received "
                f"one it cannot ({exc.strerror or exc}). Check its permissions."
            ) from None
    else:
        raise DataError(
            f"Cannot load recordings from {str(path)!r}: expected a file or a folder, received a special file "
            "(a pipe, socket or device). Point source.path at the recording files or their folder."
        )
    return has_mcap


def _source_for(path: Path, name: str) -> Any:
    from lfd.errors import PluginError

    sources = available("source")
    if name not in sources:
        what = "MCAP files (lfd recordings, ROS 2 bags)" if name == "mcap" else "npy/csv/mat files"
        why = "" if name == "mcap" else "it is not an MCAP file, and "
        fix = "" if name == "mcap" else ", or convert the data to lfd recordings (MCAP)"
        raise PluginError(
            f"Cannot read {str(path)!r}: {why}the {name!r} source that reads {what} is not available (expected "
            f"{name!r} among the sources, received {sources}). Install lfd with its built-in plugins "
            f"(pip install lfd){fix}."
        )
    return create("source", name, path=str(path))


def __getattr__(name: str) -> Any:
    if name == "TaskLibrary":
        from lfd.io.library import TaskLibrary

        return TaskLibrary
    if name == "LearnResult":
        from lfd.api import LearnResult

        return LearnResult
    raise AttributeError(f"module 'lfd' has no attribute {name!r}")
