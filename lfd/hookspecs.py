"""The hook specifications of lfd (pluggy project name ``lfd``), and the steps that observers see.

A plugin is a module (or object) with functions marked ``@lfd.hookimpl`` whose
names match the specifications below. Plugins arrive through the ``lfd``
entry-point group; see :func:`lfd.plugins.get_plugin_manager`.

Two kinds of hooks:

- the provider hook :func:`lfd_register`, where a plugin adds stage implementations;
- observer hooks around every *step* of a run (:data:`STEPS`): the MCAP run log,
  the timing of ``summary.json`` and the progress display are such observers.
  An observer sees what a step received and produced; it cannot change either.

The words: a *stage* is a slot's implementation (``dtw=numba``) and a part of the
flow chosen with ``stage=...``; a *step* is one call in the flow, such as
``distances`` for one arm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pluggy

from lfd._version import REMOVED_IN

__all__ = [
    "hookspec",
    "hookimpl",
    "StepSpec",
    "STEPS",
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


@dataclass(frozen=True)
class StepSpec:
    """The keys one step hands its observers: ``inputs`` and ``outputs`` (in this order), and what it does."""

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    doc: str


#: Every step of a run, in flow order. Steps of one arm carry ``arm`` among their inputs.
STEPS: dict[str, StepSpec] = {
    "acquire": StepSpec(
        ("source",),
        ("recordings", "paths"),
        "A live source records new demonstrations; they are appended to the recordings store "
        "(``paths``: the new files).",
    ),
    "load": StepSpec(("source",), ("recordings",), "The recordings to learn from, in load order."),
    "learn": StepSpec(
        ("recordings",),
        ("results",),
        "Low-level learning of every arm (the per-arm steps below run inside it): ``results`` maps arm -> ArmResult.",
    ),
    "distances": StepSpec(
        ("arm", "series"),
        ("distances",),
        "Per-dimension DTW distances (N, N, 7) between the arm's prepared pose series.",
    ),
    "select": StepSpec(
        ("arm", "series", "times"),
        ("selection", "recording_ids"),
        "Paper eq. 1-2: the reference and its most similar partner(s), aligned by DTW; "
        "``recording_ids`` maps selection indices to load order.",
    ),
    "gmm": StepSpec(
        ("arm", "X"),
        ("model", "log_likelihood", "scores"),
        "EM on X = [t, pose] of the aligned demonstrations; ``scores``: K -> BIC of every K tried.",
    ),
    "gmr": StepSpec(
        ("arm", "model"),
        ("trajectory", "rmse_position_m", "rmse_orientation_deg"),
        "Paper eq. 4: the learned trajectory with its covariance, and its error against the demos.",
    ),
    "quality": StepSpec(
        ("recordings",),
        ("report",),
        "The demonstration quality report: per recording and arm its rank, distance, selection, worst stretch.",
    ),
    "segment": StepSpec(
        ("recordings",),
        ("segmentation",),
        "High-level learning: labelled objects, gripper mapping, the ordered actions.",
    ),
    "store": StepSpec(("task",), ("task", "version", "path"), "The task stored as a new version in the library."),
    "figures": StepSpec(("run_dir",), ("files",), "The paper's figures written into the run directory."),
    "perceive": StepSpec(
        ("seed",),
        ("scene", "obstacles", "perception"),
        "The objects perceived on the table for the online phase, and the obstacles (``scene.obstacles``); "
        "``perception``: what a camera saw (a downsampled ``cloud``, the ``detections``, their ``errors`` "
        "against the simulator's truth), or None.",
    ),
    "match": StepSpec(
        ("scene",),
        ("task", "version", "score", "assignment", "candidates"),
        "The stored task whose objects match the scene, and every candidate's score.",
    ),
    "preview": StepSpec(("task",), ("report",), "The task played in the virtual environment: predicted checks."),
    "confirm": StepSpec(
        ("choice",),
        ("decision", "decided_by", "seconds", "decided_at", "refused"),
        "The human's green light: accepted or rejected, how it was decided, the seconds spent asking, when, and "
        "why lfd refused without a person (a predicted failure; empty otherwise).",
    ),
    "execute": StepSpec(("task",), ("report",), "The task performed, with its success checks."),
    "correct": StepSpec(
        ("task", "arm", "action", "correction"),
        ("task", "record"),
        "stage=correct: one action of one arm refitted from a corrective demonstration (``record``: what changed).",
    ),
}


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
    """Called before step ``step`` (a key of :data:`STEPS`) runs, with what it receives."""


@hookspec
def lfd_step_end(step: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
    """Called after step ``step`` returned, with what it received and produced (the keys of :data:`STEPS`)."""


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
