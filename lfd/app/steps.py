"""How a step runs: :func:`step` announces it to the observers; each step's outputs are a typed record.

A step is a plain function of its inputs that returns one of the ``NamedTuple``
records below, whose fields are the step's outputs as :data:`lfd.hookspecs.STEPS`
declares them. :func:`step` calls it between the observer hooks
(``lfd_step_start`` / ``_end`` / ``_error``, and their lfd 0.1 names
``lfd_stage_*``), so that timing, the MCAP run log and anything a third-party
plugin adds see every input and output without the steps knowing about them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple, TypeVar

import numpy as np

from lfd.hookspecs import STEPS
from lfd.types import (ArmResult, ExecutionReport, LearnedTrajectory, MixtureModel, ObjectObservation, Recording,
                       Segmentation, Selection, Task)

__all__ = ["step", "Acquired", "Loaded", "Learned", "Distances", "Selected", "Fitted", "Reproduced", "Segmented",
           "Stored", "Figures", "Perceived", "Matched", "Played", "Decided"]

Out = TypeVar("Out", bound=tuple)


class Acquired(NamedTuple):
    recordings: list[Recording]
    paths: list[str]


class Loaded(NamedTuple):
    recordings: list[Recording]


class Learned(NamedTuple):
    results: dict[str, ArmResult]


class Distances(NamedTuple):
    distances: np.ndarray  # (N, N, 7)


class Selected(NamedTuple):
    selection: Selection
    recording_ids: tuple[int, ...]


class Fitted(NamedTuple):
    model: MixtureModel
    log_likelihood: float


class Reproduced(NamedTuple):
    trajectory: LearnedTrajectory
    rmse_position_m: float
    rmse_orientation_deg: float


class Segmented(NamedTuple):
    segmentation: Segmentation


class Stored(NamedTuple):
    task: Task
    version: int
    path: str


class Figures(NamedTuple):
    files: list[str]


class Perceived(NamedTuple):
    scene: tuple[ObjectObservation, ...]


class Matched(NamedTuple):
    task: Task
    version: int
    score: float
    assignment: dict[str, str]
    candidates: list[dict[str, Any]]


class Played(NamedTuple):
    report: ExecutionReport


class Decided(NamedTuple):
    decision: str


def step(hook: Any, name: str, fn: Callable[..., Out], /, **arguments: Any) -> Out:
    """Run ``fn(**arguments)`` as step ``name`` (a key of :data:`STEPS`) between the observer hooks.

    Returns ``fn``'s record unchanged. The observers receive the step's declared
    inputs (the other arguments are the stage objects that do the work) and the
    record as a dict. A step called without its declared inputs, or returning
    other outputs, is a programming error, raised here so that no observer is surprised.
    """
    spec = STEPS[name]
    hook = _NO_OBSERVERS if hook is None else hook
    missing = [key for key in spec.inputs if key not in arguments]
    if missing:
        raise TypeError(f"step {name!r} called without its declared inputs {missing} (lfd.hookspecs.STEPS)")
    inputs = {key: arguments[key] for key in spec.inputs}
    hook.lfd_step_start(step=name, inputs=inputs)
    hook.lfd_stage_start(stage=name, inputs=inputs)
    try:
        out = fn(**arguments)
        if tuple(out._fields) != spec.outputs:  # type: ignore[attr-defined]
            raise TypeError(f"step {name!r} returned {type(out).__name__}{out._fields}: expected the outputs "  # type: ignore[attr-defined]
                            f"{spec.outputs} declared in lfd.hookspecs.STEPS")
    except BaseException as exc:
        hook.lfd_step_error(step=name, inputs=inputs, error=exc)
        hook.lfd_stage_error(stage=name, inputs=inputs, error=exc)
        raise
    outputs = out._asdict()  # type: ignore[attr-defined]
    hook.lfd_step_end(step=name, inputs=inputs, outputs=outputs)
    hook.lfd_stage_end(stage=name, inputs=inputs, outputs=outputs)
    return out


class _NoObservers:
    """The hook relay of a step run without a plugin manager (a library call): every hook does nothing."""

    def __getattr__(self, name: str) -> Callable[..., None]:
        return lambda **kwargs: None


_NO_OBSERVERS = _NoObservers()
