"""The whole run of ``python -m lfd``, top-down (paper sections 3-4).

    acquire ─► load ─► learn, per arm: distances ─► select (eq. 1-2, DTW alignment) ─► gmm (EM) ─► gmr (eq. 4)
            ─► segment ─► store ─► online: perceive ─► match ─► preview ─► confirm ─► execute

``stage=acquire | learn | online | all`` runs a part of it, ``stage=library``
manages the task library (:mod:`lfd.app.commands.library`). Each step is a
function of its inputs returning a typed record (:mod:`lfd.app.steps`), run
through :func:`~lfd.app.steps.step`, so that the observers (timing, the MCAP run
log, progress, third-party plugins) see every input and output.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd import checks
from lfd.app.config import N_POINTS, stage_params
from lfd.app.figures.learning import figure_settings
from lfd.app.online import online
from lfd.app.steps import (
    LearningStages,
    figures,
    fit_mixture,
    pairwise_distances,
    progress_of,
    read_source,
    read_store,
    record,
    regress,
    segment,
    select,
    step,
    store,
)
from lfd.app.summary import RunSummary, arm_summary, recordings_summary, task_summary
from lfd.errors import DataError, StageUnavailableError
from lfd.learning.poses import prepare_poses
from lfd.learning.quality import assess
from lfd.learning.task import assemble_task, why_no_task
from lfd.params import check_param
from lfd.plugins import create
from lfd.types import ARMS, ArmResult, Learned, Recording, Task

__all__ = ["Run", "LearningStages", "perform", "acquire", "load", "learn", "learn_arms", "learn_arm", "online"]


@dataclass
class Run:
    """What the steps of one run share: the composed config, the observers' hook, the summary, the paths."""

    cfg: Any
    run_dir: Path
    hook: Any
    summary: RunSummary
    recordings_path: Path
    library_path: Path

    def build(self, slot: str) -> Any:
        """The stage object of ``slot`` as the config describes it (``name`` + parameters)."""
        name, params = stage_params(self.cfg.get(slot), slot)
        return create(slot, name, **params)


def perform(run: Run) -> int:
    """Run the part of the flow that ``stage`` names; return the exit status."""
    stage = run.summary.stage
    if stage == "library":
        from lfd.app.commands.library import library_command

        return library_command(run)
    if stage == "correct":
        from lfd.app.commands.correct import correct_command

        return correct_command(run)
    if stage == "export":
        from lfd.app.commands.export import export_command

        return export_command(run)
    if stage in ("acquire", "all"):
        acquire(run)
        if stage == "acquire":
            return 0
    task = learn(run, load(run)) if stage in ("learn", "all") else None
    if stage == "online" or (stage == "all" and task is not None):
        return online(run)
    return 0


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
        source=run.cfg.source.name,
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
        recordings = step(run.hook, "load", read_source, source=name, reader=source, seed=int(run.cfg.seed)).recordings
        checks.require_recordings(
            recordings, f"source={name}" + (f" ({source.path})" if hasattr(source, "path") else "")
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
    return step(run.hook, "load", read_store, source=name, store=store).recordings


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
        from lfd.app.commands.library import default_task_name, sweep_job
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


def learn_arms(
    recordings: Sequence[Recording], stages: LearningStages, n_points: int = 400, hook: Any = None
) -> dict[str, ArmResult]:
    """Low-level learning of every arm present in the recordings (left first), as step ``learn``."""
    return step(hook, "learn", _learn_arms, recordings=recordings, stages=stages, n_points=n_points, hook=hook).results


def _learn_arms(recordings: Sequence[Recording], stages: LearningStages, n_points: int, hook: Any) -> Learned:
    check_param("learn_arms", "n_points", n_points, N_POINTS)
    checks.require_recordings(recordings, "learn_arms")
    checks.check_recordings(recordings)
    present = {arm for r in recordings for arm in r.arms}
    arms = [a for a in ARMS if a in present] + sorted(present - set(ARMS))
    return Learned({arm: learn_arm(arm, recordings, stages, n_points, hook) for arm in arms})


def learn_arm(
    arm: str, recordings: Sequence[Recording], stages: LearningStages, n_points: int, hook: Any = None
) -> ArmResult:
    """Low-level learning for one arm: distances, selection and alignment, GMM, GMR."""
    ids = tuple(i for i, r in enumerate(recordings) if arm in r.arms)
    streams = checks.streams_for_arm(recordings, arm)
    poses = prepare_poses([s.pose for s in streams], f"arm {arm!r}")
    times = [s.t - s.t[0] for s in streams]
    progress = progress_of(hook, f"dtw {arm}")
    distances = step(
        hook, "distances", pairwise_distances, arm=arm, series=poses, stages=stages, progress=progress
    ).distances
    selection = step(
        hook,
        "select",
        select,
        arm=arm,
        series=poses,
        times=times,
        distances=distances,
        stages=stages,
        recording_ids=ids,
    ).selection
    X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
    fitted = step(hook, "gmm", fit_mixture, arm=arm, X=X, gmm=stages.gmm, progress=progress_of(hook, f"EM {arm}"))
    out = step(hook, "gmr", regress, arm=arm, model=fitted.model, selection=selection, n_points=n_points)
    return ArmResult(
        arm,
        ids,
        selection,
        fitted.model,
        out.trajectory,
        fitted.log_likelihood,
        out.rmse_position_m,
        out.rmse_orientation_deg,
        fitted.scores,
    )


def provenance(cfg: Any, recordings: list[Recording], results: dict[str, ArmResult]) -> dict[str, Any]:
    """Which recordings the task was learned from and selected, and the composed config (JSON data)."""
    from omegaconf import OmegaConf

    return {
        "recordings": [r.name for r in recordings],
        "selected": {
            arm: [recordings[res.recording_of(i)].name for i in res.selection.selected] for arm, res in results.items()
        },
        "config": OmegaConf.to_container(cfg, resolve=True, enum_to_str=True),
    }
