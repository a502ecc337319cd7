"""The steps of a run (:data:`STEPS`), and how a step runs: :func:`step` announces it to the observers.

A step is a plain function of its inputs that returns one of the ``NamedTuple`` records of
:mod:`lfd.types`; its outputs are that record's fields (:attr:`StepSpec.outputs`, said once, by the
record). :func:`step` calls it between the observer hooks (``lfd_step_start`` / ``_end`` /
``_error``, and their lfd 0.1 names ``lfd_stage_*``), so that timing, the MCAP run log and anything a
third-party plugin adds see every input and output without the steps knowing about them. Labels such
as the arm a step works on are given apart from the data (``labels={"arm": "left"}``): the observers
see them among the inputs, the step function never receives them.

Observers never break the run they observe: :func:`notify` calls each hook implementation on its
own and turns an exception into a warning on the ``lfd.observers`` logger that names the plugin. A
stage that raises anything but an :class:`~lfd.errors.LfdError` is named by a
:class:`~lfd.errors.StageError` (slot, implementation, method, step; the original is its ``__cause__``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from pluggy import HookCaller

from lfd import types as t
from lfd.errors import LfdError
from lfd.plugins import stage_error
from lfd.stages import DTW, GMM, Compute, Progress, Selector, Stage

__all__ = ["StepSpec", "STEPS", "LearningStages", "step", "notify", "progress_of", "Progress"]

Out = TypeVar("Out", bound=tuple)


@dataclass(frozen=True)
class StepSpec:
    """One step: the labels and inputs its observers see, the record it returns, and what it does.

    ``labels`` name what the step works on (the arm, the source's name); they are passed to
    :func:`step` apart from the data and never to the step function. ``outputs`` are the fields of
    ``record``, in their order.
    """

    labels: tuple[str, ...]
    inputs: tuple[str, ...]
    record: type[tuple]
    doc: str

    @property
    def outputs(self) -> tuple[str, ...]:
        return tuple(self.record._fields)  # type: ignore[attr-defined]


_ARM = ("arm",)
_SOURCE = ("source",)

#: Every step of a run, in flow order. Steps of one arm carry the label ``arm``.
STEPS: dict[str, StepSpec] = {
    "acquire": StepSpec(
        _SOURCE,
        (),
        t.Acquired,
        "A live source records new demonstrations; they are appended to the recordings store "
        "(``paths``: the new files).",
    ),
    "load": StepSpec(_SOURCE, (), t.Loaded, "The recordings to learn from, in load order."),
    "learn": StepSpec(
        (),
        ("recordings",),
        t.Learned,
        "Low-level learning of every arm (the per-arm steps below run inside it): ``results`` maps arm -> ArmResult.",
    ),
    "distances": StepSpec(
        _ARM, ("series",), t.Distances, "Per-dimension DTW distances (N, N, 7) between the arm's prepared pose series."
    ),
    "select": StepSpec(
        _ARM,
        ("series", "times"),
        t.Selected,
        "Paper eq. 1-2: the reference and its most similar partner(s), aligned by DTW; "
        "``recording_ids`` maps selection indices to load order.",
    ),
    "gmm": StepSpec(
        _ARM, ("X",), t.Fitted, "EM on X = [t, pose] of the aligned demonstrations; ``scores``: K -> BIC of every K."
    ),
    "gmr": StepSpec(
        _ARM,
        ("model",),
        t.Reproduced,
        "Paper eq. 4: the learned trajectory with its covariance, and its error against the demos.",
    ),
    "quality": StepSpec(
        (),
        ("recordings",),
        t.Quality,
        "The demonstration quality report: per recording and arm its rank, distance, selection, worst stretch.",
    ),
    "segment": StepSpec(
        (), ("recordings",), t.Segmented, "High-level learning: labelled objects, gripper mapping, the ordered actions."
    ),
    "store": StepSpec((), ("task",), t.Stored, "The task stored as a new version in the library."),
    "figures": StepSpec((), ("run_dir",), t.Figures, "The paper's figures written into the run directory."),
    "perceive": StepSpec(
        (),
        ("seed",),
        t.Perceived,
        "The objects perceived on the table for the online phase, and the obstacles (``scene.obstacles``); "
        "``perception``: what a camera saw (a downsampled ``cloud``, the ``detections``, their ``errors`` "
        "against the simulator's truth), or None.",
    ),
    "match": StepSpec(
        (), ("scene",), t.Matched, "The task matching the scene, every candidate's score, ``why``: what was compared."
    ),
    "preview": StepSpec((), ("task",), t.Played, "The task played in the virtual environment: predicted checks."),
    "confirm": StepSpec(
        (),
        ("choice",),
        t.Decided,
        "The human's green light: accepted or rejected, how it was decided, the seconds spent asking, when, and "
        "why lfd refused without a person (a predicted failure; empty otherwise).",
    ),
    "execute": StepSpec((), ("task",), t.Played, "The task performed, with its success checks."),
    "correct": StepSpec(
        (),
        ("task", "arm", "action", "correction"),
        t.Corrected,
        "stage=correct: one action of one arm refitted from a corrective demonstration (``record``: what changed).",
    ),
}


@dataclass
class LearningStages:
    """The configured stage objects of the low-level learning (:func:`lfd.learning.arms.learn_arms`)."""

    dtw: DTW
    compute: Compute
    selector: Selector
    gmm: GMM


def step(
    hook: Any, name: str, fn: Callable[..., Out], /, labels: Mapping[str, str] | None = None, **arguments: Any
) -> Out:
    """Run ``fn(**arguments)`` as step ``name`` (a key of :data:`STEPS`) between the observer hooks.

    Returns ``fn``'s record unchanged. The observers receive the step's ``labels`` and declared
    inputs (the other arguments are the stage objects that do the work) and the record as a dict. A
    step called without its declared labels or inputs, or returning another record, is a programming
    error, raised here so that no observer is surprised. An exception that is not an
    :class:`LfdError`, from a stage among the arguments, is raised as a
    :class:`~lfd.errors.StageError` that names the stage.
    """
    spec = STEPS[name]
    given = dict(labels or {})
    missing = [key for key in spec.inputs if key not in arguments] + [k for k in spec.labels if k not in given]
    if missing or set(given) - set(spec.labels):
        raise TypeError(
            f"step {name!r} called with the labels {sorted(given)} and the arguments {sorted(arguments)}: expected "
            f"the labels {list(spec.labels)} and the inputs {list(spec.inputs)} (lfd.steps.STEPS); missing {missing}"
        )
    inputs = {**given, **{key: arguments[key] for key in spec.inputs}}
    _announce(hook, "start", name, inputs=inputs)
    try:
        out = fn(**arguments)
        if not isinstance(out, spec.record):
            raise _WrongOutputs(
                f"step {name!r} returned {type(out).__name__}{getattr(out, '_fields', '')}: expected the record "
                f"{spec.record.__name__}{spec.outputs} declared in lfd.steps.STEPS"
            )
    except BaseException as exc:
        error = _named(exc, name, arguments)
        _announce(hook, "error", name, inputs=inputs, error=error)
        if error is exc:
            raise
        if isinstance(error, KeyboardInterrupt):  # the interrupt itself, not the error that carried it
            raise error from None
        raise error from exc
    _announce(hook, "end", name, inputs=inputs, outputs=out._asdict())  # type: ignore[attr-defined]
    return out


def _announce(hook: Any, phase: str, name: str, **values: Any) -> None:
    """``lfd_step_<phase>``, then the same under lfd 0.1's name ``lfd_stage_<phase>`` (``stage=`` the step)."""
    notify(hook, f"lfd_step_{phase}", step=name, **values)
    notify(hook, f"lfd_stage_{phase}", stage=name, **values)


class _WrongOutputs(TypeError):
    """A step function returned another record than declared: lfd's programming error, no stage's."""


_PRIMARY = {"distances": "compute", "select": "selector"}  # the learning stage a step calls


def _named(exc: BaseException, step_name: str, arguments: dict[str, Any]) -> BaseException:
    """``exc`` as a :class:`StageError` naming the stage that raised it, or ``exc`` itself.

    A Ctrl-C (or SIGTERM) that arrived inside compiled code comes back as the cause of another
    error (numba's dispatcher: "SystemError: ... returned a result with an exception set"): it is
    the interrupt that is raised then, so the run stops as interrupted, not as a stage's failure.
    """
    interrupt = _interrupt_in(exc)
    if interrupt is not None:
        return interrupt
    if not isinstance(exc, Exception) or isinstance(exc, (LfdError, _WrongOutputs)):
        return exc
    stages: list[Stage] = []
    for value in arguments.values():
        if isinstance(value, LearningStages):
            names = [_PRIMARY.get(step_name, "gmm"), "compute", "selector", "dtw", "gmm"]
            stages += [getattr(value, n) for n in dict.fromkeys(names)]
        elif isinstance(value, Stage):
            stages.append(value)
        elif isinstance(getattr(value, "__self__", None), Stage):  # a bound method such as executor.preview
            stages.append(value.__self__)
    if not stages:
        return exc
    method = getattr(arguments.get("action"), "__name__", None) or step_name
    return stage_error(exc, stages, method, step_name)


def _interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt that ``exc`` is, or that caused it (its chain of causes and contexts)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return current
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return None


# --------------------------------------------------------------------------- the observer calls
_log = logging.getLogger("lfd.observers")
_warned: set[tuple[str, str]] = set()  # (plugin, hook) pairs already reported at WARNING


def notify(hook: Any, hook_name: str, **kwargs: Any) -> None:
    """Call every implementation of observer hook ``hook_name`` on its own: none may break the run.

    ``hook`` is a pluggy hook relay (``pm.hook``) or None (no observers). An implementation
    that raises is logged as a warning naming its plugin (with the traceback, once per
    plugin and hook; later failures at DEBUG), and the others are still called.
    """
    if hook is None:
        return
    caller = getattr(hook, hook_name)
    impls = caller.get_hookimpls() if isinstance(caller, HookCaller) else None
    if impls is None or any(i.hookwrapper or i.wrapper for i in impls):  # not plain pluggy implementations
        _guarded(caller, "a hook wrapper" if impls else "the hook", hook_name, kwargs)
        return
    for impl in reversed(impls):  # pluggy's own order: the last registered first
        _guarded(impl.function, impl.plugin_name, hook_name, {a: kwargs.get(a) for a in impl.argnames})


def _guarded(function: Callable[..., Any], plugin: str, hook_name: str, kwargs: dict[str, Any]) -> None:
    try:
        function(**kwargs)
    except Exception as exc:  # an observer must never break the run it observes
        what = kwargs.get("step") or kwargs.get("stage") or kwargs.get("task")
        first = (plugin, hook_name) not in _warned
        _warned.add((plugin, hook_name))
        _log.log(
            logging.WARNING if first else logging.DEBUG,
            "observer %r failed in %s (%s) and is ignored: %s: %s",
            plugin,
            hook_name,
            what,
            type(exc).__name__,
            exc,
            exc_info=first,
        )


def progress_of(hook: Any, task: str) -> Callable[[int, int], None] | None:
    """A ``progress(done, total)`` callback feeding ``lfd_progress(task=task, ...)``; None without observers."""
    if hook is None:
        return None
    return lambda done, total: notify(hook, "lfd_progress", task=task, done=int(done), total=int(total))
