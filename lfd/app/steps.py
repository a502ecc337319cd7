"""The steps of a run, and how a step runs: :func:`step` announces it to the observers.

A step is a plain function of its inputs (below) that returns one of the
``NamedTuple`` records of :mod:`lfd.types` ("step records"), whose fields are the
step's outputs as :data:`lfd.hookspecs.STEPS` declares them. :func:`step` calls it between the observer hooks
(``lfd_step_start`` / ``_end`` / ``_error``, and their lfd 0.1 names
``lfd_stage_*``), so that timing, the MCAP run log and anything a third-party
plugin adds see every input and output without the steps knowing about them.

Observers never break the run they observe: :func:`notify` calls each hook
implementation on its own and turns an exception into a warning on the
``lfd.observers`` logger that names the plugin. A stage that raises anything but
an :class:`~lfd.errors.LfdError` is named by a :class:`~lfd.errors.StageError`
(slot, implementation, method, step; the original is its ``__cause__``).
Stages whose methods accept an optional ``progress`` argument get a
``progress(done, total)`` callback that feeds the ``lfd_progress`` hook.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from lfd.app.hooks import notify, progress_of, with_progress
from lfd.checks import check_distances
from lfd.errors import LfdError
from lfd.hookspecs import STEPS
from lfd.learning.ends import pin_ends
from lfd.learning.poses import reproduction_error
from lfd.maths.gmr import TIME_SD_FLOOR, learned_trajectory
from lfd.plugins import stage_error
from lfd.stages import DTW, GMM, Compute, ScenePerception, Segmenter, Selector, Source, Stage
from lfd.types import (
    Acquired,
    ArmResult,
    Distances,
    ExecutionReport,
    Figures,
    Fitted,
    Loaded,
    Matched,
    ObjectObservation,
    Perceived,
    Played,
    Recording,
    Reproduced,
    Segmented,
    Selected,
    Selection,
    Stored,
    Task,
)

__all__ = [
    "LearningStages",
    "step",
    "notify",
    "progress_of",
    "with_progress",
    "record",
    "read_source",
    "read_store",
    "pairwise_distances",
    "select",
    "fit_mixture",
    "regress",
    "segment",
    "figures",
    "store",
    "perceive",
    "match_scene",
    "play",
]

Out = TypeVar("Out", bound=tuple)


@dataclass
class LearningStages:
    """The configured stage objects of the low-level learning."""

    dtw: DTW
    compute: Compute
    selector: Selector
    gmm: GMM


def step(hook: Any, name: str, fn: Callable[..., Out], /, **arguments: Any) -> Out:
    """Run ``fn(**arguments)`` as step ``name`` (a key of :data:`STEPS`) between the observer hooks.

    Returns ``fn``'s record unchanged. The observers receive the step's declared
    inputs (the other arguments are the stage objects that do the work) and the
    record as a dict. A step called without its declared inputs, or returning
    other outputs, is a programming error, raised here so that no observer is surprised.
    An exception that is not an :class:`LfdError`, from a stage among the arguments, is
    raised as a :class:`~lfd.errors.StageError` that names the stage.
    """
    spec = STEPS[name]
    missing = [key for key in spec.inputs if key not in arguments]
    if missing:
        raise TypeError(f"step {name!r} called without its declared inputs {missing} (lfd.hookspecs.STEPS)")
    inputs = {key: arguments[key] for key in spec.inputs}
    _announce(hook, "start", name, inputs=inputs)
    try:
        out = fn(**arguments)
        if tuple(getattr(out, "_fields", ())) != spec.outputs:
            raise _WrongOutputs(
                f"step {name!r} returned {type(out).__name__}{getattr(out, '_fields', '')}: expected the outputs "
                f"{spec.outputs} declared in lfd.hookspecs.STEPS"
            )
    except BaseException as exc:
        error = _named(exc, name, arguments)
        _announce(hook, "error", name, inputs=inputs, error=error)
        if error is exc:
            raise
        if isinstance(error, KeyboardInterrupt):  # the interrupt itself, not the error that carried it
            raise error from None
        raise error from exc
    outputs = out._asdict()  # type: ignore[attr-defined]
    _announce(hook, "end", name, inputs=inputs, outputs=outputs)
    return out


def _announce(hook: Any, phase: str, name: str, **values: Any) -> None:
    """``lfd_step_<phase>``, then the same under lfd 0.1's name ``lfd_stage_<phase>`` (``stage=`` the step)."""
    notify(hook, f"lfd_step_{phase}", step=name, **values)
    notify(hook, f"lfd_stage_{phase}", stage=name, **values)


class _WrongOutputs(TypeError):
    """A step function returned other outputs than declared: lfd's programming error, no stage's."""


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


# --------------------------------------------------------------------------- the steps
Progress = Callable[[int, int], None] | None


def record(source: str, live: Source, store: Any, seed: int, progress: Progress = None) -> Acquired:
    recordings = live.load(seed=seed, start=len(store), **with_progress(live.load, progress))
    return Acquired(recordings, [str(p) for p in store.append(recordings)])


def read_source(source: str, reader: Source, seed: int) -> Loaded:
    return Loaded(reader.load(seed=seed))


def read_store(source: str, store: Any) -> Loaded:
    return Loaded(store.load())


def pairwise_distances(arm: str, series: list[np.ndarray], stages: LearningStages, progress: Progress) -> Distances:
    distances = stages.compute.pairwise(stages.dtw, series, progress)
    owner = f"DTW backend {type(stages.dtw).__name__} (through {type(stages.compute).__name__})"
    return Distances(check_distances(distances, len(series), owner))


def select(
    arm: str,
    series: list[np.ndarray],
    times: list[np.ndarray],
    distances: np.ndarray,
    stages: LearningStages,
    recording_ids: tuple[int, ...],
) -> Selected:
    return Selected(stages.selector.select(series, times, distances, stages.dtw), recording_ids)


def fit_mixture(arm: str, X: np.ndarray, gmm: GMM, progress: Progress = None) -> Fitted:
    gmm.fit(X, **with_progress(gmm.fit, progress))
    assert gmm.log_likelihood_ is not None, f"{type(gmm).__name__}.fit did not set log_likelihood_"
    scores = getattr(gmm, "n_components_scores_", None) or getattr(gmm, "bic_", None) or {}
    return Fitted(gmm.model_, float(gmm.log_likelihood_), {int(k): float(v) for k, v in scores.items()})


def regress(arm: str, model: Any, selection: Selection, n_points: int) -> Reproduced:
    """Paper eq. 4 on ``n_points`` times, with the ends pinned to the demonstrations' (:mod:`lfd.learning.ends`)."""

    # the paper's pair (k=2) as fitted (eq. 4); the floor against jumps is for more demonstrations, where EM fits
    # components far narrower than their spacing (on the pair it only blurs: right arm RMSE 5.8 -> 8.8 mm)
    floor = TIME_SD_FLOOR if len(selection.aligned) > 2 else 0.0

    def at(t: np.ndarray) -> Any:
        return pin_ends(learned_trajectory(model, t, floor), selection)

    rmse_pos, rmse_deg = reproduction_error(selection, lambda t: at(t).pose)
    return Reproduced(at(np.linspace(selection.t[0], selection.t[-1], n_points)), rmse_pos, rmse_deg)


def segment(recordings: list[Recording], results: dict[str, ArmResult], segmenter: Segmenter) -> Segmented:
    return Segmented(segmenter.segment(recordings, results))


def figures(
    run_dir: Path,
    recordings: list[Recording],
    results: dict[str, ArmResult],
    task: Task | None,
    quality: dict[str, Any] | None = None,
    file_format: str = "png",
) -> Figures:
    from lfd.app.figures.learning import save_learning_figures

    return Figures(save_learning_figures(run_dir, recordings, results, task, quality, file_format))


def store(task: Task, path: Path, activate: bool = True) -> Stored:
    """Add ``task`` as a new version; ``activate=False`` (a sweep job) keeps the version matching uses, and says so."""
    from lfd.io.library import TaskLibrary

    with TaskLibrary(path) as lib:
        version = lib.add(task, activate=activate)
        stored = lib.get(task.name, version)
        active = lib.active_version(task.name)
    if active != version:
        print(
            f"stored task {task.name!r} as version {version} without activating it (a job of a -m sweep): "
            f"stage=online keeps using version {active}. To use this one: python -m lfd stage=library "
            f"library.action=activate library.task={task.name} library.version={version}"
        )
    return Stored(stored, version, str(path))


def perceive(seed: int, perception: ScenePerception) -> Perceived:
    return Perceived(tuple(perception.perceive(seed=seed)))


def match_scene(scene: tuple[ObjectObservation, ...], library_path: Path) -> Matched:
    import dataclasses

    from lfd.io.library import TaskLibrary
    from lfd.online.matching import match

    with TaskLibrary(library_path) as lib:
        result = match(lib, scene)
    assert result.loaded is not None
    return Matched(
        result.loaded,
        result.version,
        float(result.score),
        dict(result.assignment),
        [dataclasses.asdict(c) for c in result.candidates],
    )


def play(
    task: Task,
    scene: tuple[ObjectObservation, ...],
    action: Callable[..., ExecutionReport],
    progress: Progress = None,
    obstacles: tuple[ObjectObservation, ...] = (),
) -> Played:
    extra = {"obstacles": obstacles} if obstacles else {}  # executors without obstacle support keep working
    return Played(action(task, scene, **with_progress(action, progress), **extra))
