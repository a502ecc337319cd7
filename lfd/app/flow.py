"""The whole run of ``python -m lfd``, top-down (paper sections 3-4).

    acquire ─► load ─► learn, per arm: distances ─► select (eq. 1-2, DTW alignment) ─► gmm (EM) ─► gmr (eq. 4)
            ─► segment ─► store ─► online: perceive ─► match ─► preview ─► confirm ─► execute

``stage=acquire | learn | online | all`` runs a part of it (:func:`lfd.app.perform.perform`; the
other stages: :mod:`lfd.app.commands`). Each step is a
function of its inputs returning a typed record (:mod:`lfd.app.steps`; the
learning of each arm: :mod:`lfd.learning.arms`), run through :func:`lfd.steps.step`,
so that the observers (timing, the MCAP run log, progress, third-party plugins)
see every input and output.
"""

from __future__ import annotations

from typing import Any

from lfd import checks
from lfd.app.figures.learning import figure_settings
from lfd.app.online import online
from lfd.app.run import Run, default_task_name, sweep_job
from lfd.app.steps import figures, read_source, read_store, record, segment, store
from lfd.app.summary import arm_summary, recordings_summary, task_summary
from lfd.errors import DataError, StageUnavailableError
from lfd.learning.arms import learn_arms
from lfd.learning.quality import assess
from lfd.learning.task import assemble_task, why_no_task
from lfd.steps import LearningStages, progress_of, step
from lfd.types import ArmResult, Recording, Task

__all__ = ["acquire", "load", "learn", "online"]


# --------------------------------------------------------------------------- acquire and load
def acquire(run: Run) -> list[Recording]:
    """Record new demonstrations with a live source and append them to the recordings store."""
    from lfd.io.store import RecordingStore

    source = run.build("source")
    if not type(source).live:
        raise StageUnavailableError(
            f"stage=acquire records new demonstrations, which needs a live source such as source=sim: "
            f"received source={run.cfg.source.name}, which reads existing recordings. "
            f"Use stage=learn with this source, or source=sim for stage=acquire."
        )
    store = RecordingStore(run.recordings_path)
    out = step(
        run.hook,
        "acquire",
        record,
        labels={"source": run.cfg.source.name},
        live=source,
        store=store,
        seed=int(run.cfg.seed),
        progress=progress_of(run.hook, "acquire"),
    )
    run.summary.acquire = {
        "new_recordings": len(out.recordings),
        "total_recordings": len(store),
        "mistakes": [r.meta.get("mistake") for r in out.recordings],
    }
    return out.recordings


def load(run: Run) -> list[Recording]:
    """The recordings to learn from: the store for a live source, else what the source reads."""
    source = run.build("source")
    name = run.cfg.source.name
    if not type(source).live:
        recordings = step(
            run.hook, "load", read_source, labels={"source": name}, reader=source, seed=int(run.cfg.seed)
        ).recordings
        checks.require_recordings(
            recordings, f"source={name}" + (f" ({path})" if (path := source.get_params(deep=False).get("path")) else "")
        )
        return recordings
    from lfd.io.store import RecordingStore

    store = RecordingStore(run.recordings_path)
    if len(store) == 0:
        raise DataError(
            f"No recordings to learn from: the recordings store {run.recordings_path} is empty "
            f"(expected at least two demonstrations, received 0). Run `python -m lfd stage=acquire` "
            "first, or learn from files with source=files source.path=<file or folder>."
        )
    return step(run.hook, "load", read_store, labels={"source": name}, store=store).recordings


# --------------------------------------------------------------------------- learn
def learn(run: Run, recordings: list[Recording]) -> Task | None:
    """Low-level learning per arm, then high-level learning and the library when the data allow."""
    cfg = run.cfg
    stages = LearningStages(run.build("dtw"), run.build("compute"), run.build("selector"), run.build("gmm"))
    results = learn_arms(recordings, stages, int(cfg.n_points), run.hook)
    run.summary.arms = {arm: arm_summary(result) for arm, result in results.items()}
    run.summary.quality = step(
        run.hook, "quality", assess, recordings=recordings, results=results, dtw=stages.dtw
    ).report
    run.summary.recordings = recordings_summary(recordings)
    task = None
    why = why_no_task(recordings)
    if why is None:
        segmentation = step(
            run.hook, "segment", segment, recordings=recordings, results=results, segmenter=run.build("segmenter")
        ).segmentation
        from lfd.io.task_names import check_task_name

        activate = not sweep_job()  # a -m sweep's jobs never replace the task that stage=online uses
        name = check_task_name(default_task_name(cfg), "task")  # task=<name>, else derived from the source
        learned = assemble_task(name, segmentation, results, provenance(cfg, recordings, results))
        task = step(run.hook, "store", store, task=learned, path=run.library_path, activate=activate).task
        run.summary.task = {**task_summary(task), "activated": activate}
    else:
        run.summary.task = {"stored": False, "why": why}
    settings = figure_settings(cfg.figures)
    if settings.enabled:
        run.summary.figures = step(
            run.hook,
            "figures",
            figures,
            run_dir=run.run_dir,
            recordings=recordings,
            results=results,
            task=task,
            quality=run.summary.quality,
            file_format=settings.format,
        ).files
    return task


def provenance(cfg: Any, recordings: list[Recording], results: dict[str, ArmResult]) -> dict[str, Any]:
    """Which recordings the task was learned from and selected, and the composed config (JSON data)."""
    from omegaconf import OmegaConf

    from lfd.online.step_limits import demonstrated_limits

    return {
        "recordings": [r.name for r in recordings],
        "selected": {
            arm: [recordings[res.recording_of(i)].name for i in res.selection.selected] for arm, res in results.items()
        },
        "config": OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
        # the preview's within_step_limits: each arm's selected demonstrations' largest speeds
        "step_limits": {
            arm: demonstrated_limits([recordings[res.recording_of(i)].arms[arm] for i in res.selection.selected])
            for arm, res in results.items()
        },
    }
