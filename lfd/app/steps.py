"""The application's step functions: acquire, load, segment, store, figures and the online phase's.

Each is a plain function of its inputs that returns its record of :mod:`lfd.types`; the flow runs it
through :func:`lfd.steps.step` (the steps, their records and the observer calls are in the core:
:mod:`lfd.steps`; the learning of each arm is :mod:`lfd.learning.arms`). Labels such as the source's
name are given to ``step()``, never to these functions.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from lfd.stages import ScenePerception, Segmenter, Source
from lfd.steps import Progress
from lfd.types import (
    Acquired,
    ArmResult,
    ExecutionReport,
    Figures,
    Loaded,
    Matched,
    ObjectObservation,
    Perceived,
    Played,
    Recording,
    Segmented,
    Stored,
    Task,
)

__all__ = ["record", "read_source", "read_store", "segment", "figures", "store", "perceive", "match_scene", "play"]


def record(live: Source, store: Any, seed: int, progress: Progress = None) -> Acquired:
    recordings = live.load(seed=seed, start=len(store), progress=progress)
    return Acquired(recordings, [str(p) for p in store.append(recordings)])


def read_source(reader: Source, seed: int) -> Loaded:
    return Loaded(reader.load(seed=seed))


def read_store(store: Any) -> Loaded:
    return Loaded(store.load())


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


def match_scene(
    scene: tuple[ObjectObservation, ...], library_path: Path, workspace: dict[str, dict[str, Any]] | None = None
) -> Matched:
    """The matched task; ``workspace``: the executor's (:meth:`lfd.stages.Executor.workspace`), for the refusals."""
    import dataclasses

    from lfd.io.library import TaskLibrary
    from lfd.online.matching import match

    with TaskLibrary(library_path) as lib:
        result = match(lib, scene, workspace=workspace)
    assert result.loaded is not None
    return Matched(
        result.loaded,
        result.version,
        float(result.score),
        dict(result.assignment),
        [dataclasses.asdict(c) for c in result.candidates],
        result.why,
    )


def play(
    task: Task,
    scene: tuple[ObjectObservation, ...],
    action: Callable[..., ExecutionReport],
    progress: Progress = None,
    obstacles: tuple[ObjectObservation, ...] = (),
) -> Played:
    # Executor.preview and execute take both in the contract (lfd.stages.Executor)
    return Played(action(task, scene, progress=progress, obstacles=obstacles))
