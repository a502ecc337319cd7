"""The hook specifications of lfd (pluggy project name ``lfd``), and the steps that observers see.

A plugin is a module (or object) with functions marked ``@lfd.hookimpl`` whose
names match the specifications below. Plugins arrive through the ``lfd``
entry-point group; see :func:`lfd.plugins.get_plugin_manager`.

Two kinds of hooks:

- the provider hook :func:`lfd_register`, where a plugin adds stage implementations;
- observer hooks around every *step* of a run (:data:`lfd.steps.STEPS`, also ``lfd.hookspecs.STEPS``:
  each step's labels, inputs and record): the MCAP run log,
  the timing of ``summary.json`` and the progress display are such observers.
  An observer sees what a step received and produced; it cannot change either.

The words: a *stage* is a slot's implementation (``dtw=numba``) and a part of the
flow chosen with ``stage=...``; a *step* is one call in the flow, such as
``distances`` for one arm.
"""

from __future__ import annotations

from typing import Any

import pluggy

from lfd._version import REMOVED_IN

__all__ = [
    "hookspec",
    "hookimpl",
    "lfd_register",
    "lfd_step_start",
    "lfd_step_end",
    "lfd_step_error",
    "lfd_progress",
    "lfd_stage_start",
    "lfd_stage_end",
    "lfd_stage_error",
]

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
def lfd_step_start(step: str, inputs: dict[str, Any]) -> None:
    """Called before step ``step`` (a key of :data:`lfd.steps.STEPS`) runs, with its labels and inputs."""


@hookspec
def lfd_step_end(step: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
    """Called after step ``step`` returned, with what it received and produced (its record's fields)."""


@hookspec
def lfd_step_error(step: str, inputs: dict[str, Any], error: BaseException) -> None:
    """Called when step ``step`` raised ``error``; the error propagates afterwards."""


@hookspec
def lfd_progress(task: str, done: int, total: int) -> None:
    """Called by long computations to report progress: ``done`` of ``total`` (never more).

    Tasks: ``dtw <arm>`` (blocks of the distance matrices), ``EM <arm>`` (iterations, up to
    ``max_iter`` per candidate K), ``acquire`` (teachers), ``preview`` and ``execute``
    (controller ticks of an estimated total). The progress bar (``lfd_compute``) is such an observer.
    """


# The names of lfd 0.1 for the step hooks: still called with every step, for observers written against them;
# implementing one warns (pluggy's warn_on_impl, when the plugin is registered).
def _renamed(old: str, new: str) -> DeprecationWarning:
    return DeprecationWarning(
        f"The hook {old} is deprecated since lfd 0.2.0 and will be removed in lfd {REMOVED_IN}: "
        f"implement {new} instead (the same arguments, with 'step' for 'stage')."
    )


@hookspec(warn_on_impl=_renamed("lfd_stage_start", "lfd_step_start"))
def lfd_stage_start(stage: str, inputs: dict[str, Any]) -> None:
    """Deprecated name of :func:`lfd_step_start` (``stage`` is the step's name); removed in lfd 0.3.0."""


@hookspec(warn_on_impl=_renamed("lfd_stage_end", "lfd_step_end"))
def lfd_stage_end(stage: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
    """Deprecated name of :func:`lfd_step_end`; removed in lfd 0.3.0."""


@hookspec(warn_on_impl=_renamed("lfd_stage_error", "lfd_step_error"))
def lfd_stage_error(stage: str, inputs: dict[str, Any], error: BaseException) -> None:
    """Deprecated name of :func:`lfd_step_error`; removed in lfd 0.3.0."""


def __getattr__(name: str) -> Any:
    # the steps are declared in lfd.steps (with their records); found here too, where observers look, without
    # loading lfd.steps (numpy, the stage contracts) on ``import lfd``
    if name in ("STEPS", "StepSpec"):
        import lfd.steps

        return getattr(lfd.steps, name)
    raise AttributeError(f"module 'lfd.hookspecs' has no attribute {name!r}")
