"""The parts of the flow a run can perform: acquire, learn, online, library.

Each function takes the composed config and returns its part of
``summary.json``; :mod:`lfd.app` wires them to ``stage=...``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from lfd import __version__
from lfd.config import stage_params
from lfd.errors import DataError, StageUnavailableError
from lfd.pipeline import LearningStages, learn, run_stage, trajectory_summary
from lfd.plugins import create
from lfd.types import Recording, Task


def build(cfg: Any, slot: str) -> Any:
    """The stage object of ``slot`` as the config describes it (``name`` + parameters)."""
    name, params = stage_params(cfg[slot])
    params.pop("confirm", None)  # read by the online flow, not a constructor argument
    return create(slot, name, **params)


class Context:
    """What the parts of one run share: the config, the observer hooks, the run directory."""

    def __init__(self, cfg: Any, run_dir: Path, hook: Any) -> None:
        self.cfg = cfg
        self.run_dir = run_dir
        self.hook = hook
        self.summary: dict[str, Any] = {"lfd_version": __version__, "stage": str(cfg.stage.value
                                        if hasattr(cfg.stage, "value") else cfg.stage), "seconds": {}}
        self.recordings_path = Path(cfg.paths.recordings).absolute()
        self.library_path = Path(cfg.paths.library).absolute()
        self.summary["paths"] = {"recordings": str(self.recordings_path), "library": str(self.library_path),
                                 "run_dir": str(run_dir.absolute())}

    def timed(self, name: str, fn: Any) -> Any:
        start = time.perf_counter()
        try:
            return fn()
        finally:
            self.summary["seconds"][name] = round(time.perf_counter() - start, 4)


def acquire(ctx: Context) -> list[Recording]:
    """Record new demonstrations with a live source and append them to the recordings store."""
    from lfd.recordings import RecordingStore

    source = build(ctx.cfg, "source")
    if not type(source).live:
        raise StageUnavailableError(
            f"stage=acquire records new demonstrations, which needs a live source such as source=sim: "
            f"received source={ctx.cfg.source.name}, which reads existing recordings. "
            f"Use stage=learn with this source, or source=sim for stage=acquire."
        )
    store = RecordingStore(ctx.recordings_path)
    start = len(store)
    out = ctx.timed("acquire", lambda: run_stage(ctx.hook, "acquire", {"source": ctx.cfg.source.name},
                                                 lambda: _acquire(source, store, ctx, start)))
    ctx.summary["acquire"] = {"new_recordings": len(out["recordings"]), "total_recordings": len(store),
                              "mistakes": [r.meta.get("mistake") for r in out["recordings"]]}
    return out["recordings"]


def _acquire(source: Any, store: Any, ctx: Context, start: int) -> dict[str, Any]:
    recordings = source.load(seed=int(ctx.cfg.seed), start=start)
    paths = store.append(recordings)
    return {"recordings": recordings, "paths": [str(p) for p in paths]}


def load_for_learning(ctx: Context) -> list[Recording]:
    """The recordings to learn from: the store for a live source, else what the source reads."""
    source = build(ctx.cfg, "source")
    if type(source).live:
        from lfd.recordings import RecordingStore

        store = RecordingStore(ctx.recordings_path)
        if len(store) == 0:
            raise DataError(
                f"No recordings to learn from: the recordings store {ctx.recordings_path} is empty "
                f"(expected at least two demonstrations, received 0). Run `python -m lfd stage=acquire` "
                "first, or learn from files with source=files source.path=<file or folder>."
            )
        loader = store.load
    else:
        loader = lambda: source.load(seed=int(ctx.cfg.seed))  # noqa: E731
    return ctx.timed("load", lambda: run_stage(ctx.hook, "load", {"source": ctx.cfg.source.name},
                                               lambda: {"recordings": loader()}))["recordings"]


def learn_stage(ctx: Context, recordings: list[Recording]) -> Task | None:
    """Low-level learning per arm, then high-level learning and the library when the data allow."""
    cfg = ctx.cfg
    stages = LearningStages(dtw=build(cfg, "dtw"), compute=build(cfg, "compute"),
                            selector=build(cfg, "selector"), gmm=build(cfg, "gmm"))
    progress = lambda done, total: ctx.hook.lfd_progress(task="dtw", done=done, total=total)  # noqa: E731
    results, metrics = ctx.timed("learn", lambda: learn(recordings, stages, int(cfg.n_points), ctx.hook, progress))
    ctx.summary["arms"] = {arm: trajectory_summary(results[arm], metrics[arm]) for arm in results}
    ctx.summary["recordings"] = [{"name": r.name, "teacher": r.teacher, "mistake": r.meta.get("mistake")}
                                 for r in recordings]
    task = None
    why = _why_no_high_level(recordings)
    if why is None:
        segmenter = build(cfg, "segmenter")
        seg = run_stage(ctx.hook, "segment", {}, lambda: {"segmentation": segmenter.segment(recordings, results)})
        from lfd.library import task_from_segmentation

        task = task_from_segmentation(str(cfg.task), seg["segmentation"], results,
                                      _provenance(cfg, recordings, results))
        task = _store(ctx, task)
        ctx.summary["task"] = {"name": task.name, "version": task.version,
                               "actions": [f"{a.kind} {a.arm} {a.object_id}" for a in task.actions]}
    else:
        ctx.summary["task"] = {"stored": False, "why": why}
    if cfg.figures:
        from lfd.figures import save_learning_figures

        ctx.summary["figures"] = ctx.timed("figures", lambda: save_learning_figures(
            ctx.run_dir, recordings, results, task))
    return task


def _why_no_high_level(recordings: list[Recording]) -> str | None:
    """High-level learning needs gripper events and perceived objects; say which is missing."""
    if not all(r.objects for r in recordings):
        return "the recordings carry no perceived objects, so no task can be segmented or stored"
    if not any(s.has_gripper_events for r in recordings for s in r.arms.values()):
        return "the recordings carry no gripper events, so no actions can be segmented"
    return None


def _provenance(cfg: Any, recordings: list[Recording], results: dict[str, Any]) -> dict[str, Any]:
    from omegaconf import OmegaConf

    return {
        "recordings": [r.name for r in recordings],
        "selected": {arm: [recordings[res.recording_of(i)].name for i in res.selection.selected]
                     for arm, res in results.items()},
        "config": OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
        "lfd_version": __version__,
    }


def _store(ctx: Context, task: Task) -> Task:
    from lfd.library import TaskLibrary

    def add() -> dict[str, Any]:
        with TaskLibrary(ctx.library_path) as lib:
            version = lib.add(task)
            stored = lib.get(task.name, version)
        return {"task": stored, "version": version, "path": str(ctx.library_path)}

    return run_stage(ctx.hook, "library", {}, add)["task"]


def print_paths(ctx: Context, out: Any = sys.stdout) -> None:
    print(f"recordings store: {ctx.recordings_path}", file=out)
    print(f"task library:     {ctx.library_path}", file=out)
    print(f"run directory:    {ctx.run_dir.absolute()}", file=out)
