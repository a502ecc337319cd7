"""The hook specifications of lfd (pluggy project name ``lfd``).

A plugin is a module (or object) with functions marked ``@lfd.hookimpl`` whose
names match the specifications below. Plugins arrive through the ``lfd``
entry-point group; see :func:`lfd.plugins.get_plugin_manager`.
"""

from __future__ import annotations

from typing import Any

import pluggy

hookspec = pluggy.HookspecMarker("lfd")
hookimpl = pluggy.HookimplMarker("lfd")


@hookspec
def lfd_register(registry: Any) -> None:
    """Add stage implementations to ``registry``.

    Call ``registry.add(slot, name, cls)`` once per implementation, e.g.
    ``registry.add("dtw", "numba", NumbaDTW)``. ``cls`` must subclass the slot's
    contract in :mod:`lfd.stages`. Import heavy dependencies inside the stage's
    methods, not at module level: registration must stay cheap.
    """


@hookspec
def lfd_stage_start(stage: str, inputs: dict[str, Any]) -> None:
    """Called before a pipeline stage runs, with the data it receives."""


@hookspec
def lfd_stage_end(stage: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
    """Called after a pipeline stage returned, with what it received and produced."""


@hookspec
def lfd_stage_error(stage: str, inputs: dict[str, Any], error: BaseException) -> None:
    """Called when a pipeline stage raised ``error``; the error propagates afterwards."""


@hookspec
def lfd_progress(task: str, done: int, total: int) -> None:
    """Called by long computations (blocks of the DTW matrices) to report progress."""
