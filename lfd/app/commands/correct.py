"""``python -m lfd stage=correct task=<name> correct.arm=<arm> correct.action=<kind or index>``.

After a rejected preview, the teacher shows again only the action that was wrong;
lfd refits that part of the stored task and stores the result as a new version
(:mod:`lfd.learning.correction_fit`), without recording or relearning the rest.

    load the task ─► record (or read) the correction ─► correct ─► store

The correction comes from ``correct.path`` (a file that ``source=files`` or
``source=mcap`` reads: the part alone, or a whole demonstration of the arm, which
is cut at its gripper events), or, when that is null, from the live source: with
``source=sim`` a simulated teacher demonstrates the arm's part once more, without a
mistake. The recording is kept in the run directory (``correction/``); the
recordings store is not touched (it holds whole demonstrations only). Nothing is
stored unless every step succeeded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lfd.app.run import Run, default_task_name, sweep_job
from lfd.app.steps import read_source, store
from lfd.errors import DataError, LibraryError, StageUnavailableError
from lfd.io.task_names import check_task_name
from lfd.learning.correction import INSTANTS, action_list
from lfd.learning.correction_fit import correct_task
from lfd.plugins import create
from lfd.steps import step
from lfd.types import Corrected, Loaded, Recording, Task

__all__ = ["RELEARN_HINT", "correct_command", "correction_hint", "suggest_corrections"]

#: the other way on after a rejection or a failed execution: more whole demonstrations
RELEARN_HINT = (
    "To improve the task, record more demonstrations and relearn:\n"
    "  python -m lfd stage=acquire        # appends new teachers to the recordings store\n"
    "  python -m lfd stage=learn          # relearns; the library keeps the earlier version"
)


def correct_command(run: Run) -> int:
    """Correct one action of one arm of a stored task and store the new version; return the exit status."""
    from lfd.io.library import TaskLibrary

    cfg, options = run.cfg, run.cfg.correct
    name = default_task_name(cfg)
    if not run.library_path.exists():
        raise LibraryError(
            f"stage=correct needs a stored task, but there is no task library at {run.library_path}: expected "
            "the library file of a learn stage. Run `python -m lfd` (or stage=learn) first, or set paths.library."
        )
    with TaskLibrary(run.library_path) as lib:
        name = check_task_name(name, "task", lib)  # a name stored by an older lfd is still corrected
        task = lib.get(name, options.version)
    if options.arm is None or options.action is None:
        raise DataError(
            f"stage=correct needs the arm and the action to correct: expected correct.arm=<arm> and "
            f"correct.action=<kind or index>, received correct.arm={options.arm}, correct.action={options.action}. "
            f"Task {task.name!r} v{task.version} has these actions:\n{action_list(task)}"
        )
    arm, action = str(options.arm), str(options.action)
    recording = _correction(run, task, arm)
    saved = _keep(recording, run.run_dir)
    out = step(
        run.hook,
        "correct",
        _correct,
        task=task,
        arm=arm,
        action=action,
        correction=recording,
        dtw=run.build("dtw"),
        gmm=run.build("gmm"),
        blend_s=float(options.blend_s),
        source=str(options.path) if options.path else f"source={cfg.source.name}",
    )
    stored = step(run.hook, "store", store, task=out.task, path=run.library_path, activate=not sweep_job()).task
    run.summary.correct = {
        **out.record,
        "task": stored.name,
        "version": stored.version,
        "recording_path": str(saved),
    }
    kind = out.record["action"]["kind"]
    print(
        f"corrected the {kind} of the {arm} arm of task {stored.name!r} v{task.version}: stored as version "
        f"{stored.version} (window {out.record['window_s'][0]:.2f}-{out.record['window_s'][1]:.2f} s, "
        f"{out.record['n_components']} components, largest change {out.record['max_change_m'] * 1000:.0f} mm)\n"
        "Preview it: python -m lfd stage=online"
    )
    return 0


def _correct(task: Task, arm: str, action: str, correction: Recording, dtw: Any, gmm: Any, **kw: Any) -> Corrected:
    new, record = correct_task(task, arm, action, correction, dtw, gmm, **kw)
    return Corrected(new, record)


def _correction(run: Run, task: Task, arm: str) -> Recording:
    """The corrective recording: read from ``correct.path``, or demonstrated once by the live source."""
    cfg = run.cfg
    path = cfg.correct.path
    if path:
        where = Path(str(path))
        slot_name = "mcap" if where.suffix.lower() == ".mcap" or (where.is_dir() and _bag(where)) else "files"
        reader = create("source", slot_name, path=str(path))
        recordings = step(
            run.hook, "load", read_source, labels={"source": slot_name}, reader=reader, seed=int(cfg.seed)
        ).recordings
        if len(recordings) != 1:
            raise DataError(
                f"correct.path={path} holds {len(recordings)} recordings: expected exactly one corrective "
                "demonstration. Point correct.path at one file."
            )
        return recordings[0]
    source = run.build("source")
    if not type(source).live:
        raise StageUnavailableError(
            f"stage=correct needs a corrective demonstration: expected correct.path=<file> or a live source "
            f"(source=sim) to record it, received correct.path=null and source={cfg.source.name}, which only reads "
            "existing recordings. Record the part and pass it with correct.path=<file>."
        )
    from lfd.io.store import RecordingStore

    # one teacher, told what was wrong: no mistake this time
    one = "n_teachers" in source.get_params(deep=False)  # a simulated cell's teachers: one, without mistakes
    teacher = source.set_params(n_teachers=1, mistake_probability=0.0) if one else source
    start = len(RecordingStore(run.recordings_path)) if run.recordings_path.exists() else 0
    return step(
        run.hook,
        "load",
        _demonstrate,
        labels={"source": cfg.source.name},
        reader=teacher,
        seed=int(cfg.seed),
        start=start,
    ).recordings[0]


def _bag(folder: Path) -> bool:
    """A folder of MCAP files (a ROS 2 bag, or lfd recordings) is read by source=mcap."""
    return any(folder.glob("*.mcap"))


def _demonstrate(reader: Any, seed: int, start: int) -> Loaded:
    return Loaded(reader.load(seed=seed, start=start))


def _keep(recording: Recording, run_dir: Path) -> Path:
    """Save the correction in the run directory (an lfd recording file): the provenance points at it."""
    from lfd.io.recordings import save_recording

    folder = run_dir / "correction"
    folder.mkdir(parents=True, exist_ok=True)
    stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in (recording.name or "correction"))
    return save_recording(recording, folder / f"{stem}.mcap")


def suggest_corrections(task: Task, failed: list[str], details: dict[str, Any] | None = None) -> list[tuple[str, str]]:
    """The (arm, action kind) pairs that a rejected or failed run's checks point at, in task order.

    ``<arm>_grasps_<box>`` points at that arm's grasp, ``<box>_<relation>_<base>`` at the carry of
    the arm that picks the box, ``<arm>_retreated`` at its retreat, ``no_collision`` at the carry
    of the arms that collided, anything else at every arm's carry.
    """
    assignment = dict((details or {}).get("assignment") or task.labels)
    picks = {assignment.get(label, label): label.split("_pick_")[0] for label in assignment if "_pick_" in label}
    arms = list(dict.fromkeys(a.arm for a in task.actions))
    out: list[tuple[str, str]] = []
    for check in failed:
        head = check.split("_")[0]
        if check.endswith("_retreated") and head in arms:
            out.append((head, "retreat"))
        elif "_grasps_" in check and head in arms:
            out.append((head, "grasp"))
        elif check == "no_collision":
            hit = (details or {}).get("collisions") or {}
            out += [(a, "carry") for a in arms if a in hit] or [(a, "carry") for a in arms]
        elif head in picks:
            out.append((picks[head], "carry"))
        else:
            out += [(a, "carry") for a in arms]
    kinds = {(a.arm, a.kind) for a in task.actions}
    return [s for s in dict.fromkeys(out) if s in kinds]


def correction_hint(task: Task, failed: list[str], details: dict[str, Any] | None = None) -> str:
    """The lines that offer a corrective demonstration after a rejection (empty when nothing fits)."""
    pairs = (
        suggest_corrections(task, failed, details) or [(a.arm, a.kind) for a in task.actions if a.kind == "carry"][:1]
    )
    if not pairs:
        return ""
    lines = ["Or show again only the part that was wrong, and refit just that part (a new task version):"]
    for arm, kind in pairs:
        note = "  # needs the gripper event" if kind in INSTANTS else ""
        lines.append(f"  python -m lfd stage=correct task={task.name} correct.arm={arm} correct.action={kind}{note}")
    return "\n".join(lines)
