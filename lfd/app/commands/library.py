"""``python -m lfd stage=library library.action=list|show|delete|activate``: manage the Task Robot Library.

Also the check of ``task=`` at start-up (:func:`check_task_option`). The task's default name and whether a
stored version becomes the active one are the run's (:mod:`lfd.app.run`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.app.run import Run
from lfd.errors import LibraryError
from lfd.io.library import TaskLibrary
from lfd.io.task_names import check_task_name
from lfd.types import Task

__all__ = [
    "library_command",
    "check_task_option",
    "format_listing",
    "format_task",
]

_NEEDS_TASK = ("show", "delete", "activate")


def library_command(run: Run) -> int:
    """List, show, delete or activate tasks of the library at ``paths.library``.

    list and show open the library read-only where it cannot be written (a read-only
    folder or file); delete and activate need write access and say so.
    """
    cfg = run.cfg.library
    action = cfg.action.value if hasattr(cfg.action, "value") else str(cfg.action)
    if not run.library_path.exists() and not run.library_path.is_symlink():
        raise LibraryError(
            f"No task library at {run.library_path}: expected a library file written by a learn stage, "
            "received a path that does not exist. Run `python -m lfd` (or stage=learn) first, "
            "or point paths.library at an existing library."
        )
    if action in _NEEDS_TASK and not cfg.task:
        raise LibraryError(
            f"library.action={action} needs a task name: expected library.task=<name>, received none. "
            "List the tasks with stage=library library.action=list."
        )
    if action == "activate" and cfg.version is None:
        raise LibraryError(
            f"library.action=activate needs a version: expected library.version=<n>, received none. "
            f"List the versions of {cfg.task!r} with stage=library library.action=list."
        )
    with TaskLibrary(run.library_path) as lib:
        if action in _NEEDS_TASK:  # a name stored before the grammar existed can still be shown and deleted
            check_task_name(cfg.task, "library.task", lib)
        if action == "list":
            print(format_listing(lib))
        elif action == "show":
            print(format_task(lib.get(cfg.task, cfg.version), lib.active_version(cfg.task)))
        elif action == "delete":
            before = lib.active_version(cfg.task)
            lib.delete(cfg.task, cfg.version)
            which = f"version {cfg.version}" if cfg.version is not None else "all versions"
            print(f"deleted task {cfg.task!r} ({which}) from {run.library_path}")
            after = lib.active_version(cfg.task)
            if cfg.version is not None and before == cfg.version and after is not None:
                print(f"version {cfg.version} was the active one: matching now uses version {after} (the newest)")
        else:
            lib.activate(cfg.task, cfg.version)
            print(f"task {cfg.task!r} version {cfg.version} is now the active one in {run.library_path}")
    run.summary.library = {"action": action, "task": cfg.task, "version": cfg.version}
    return 0


def check_task_option(cfg: Any) -> None:
    """At start-up: refuse a ``task=`` that a learning stage would store under a name outside the grammar.

    The stages that read a stored task (library, correct, export) check their name against the
    library instead, where a name stored by an older lfd is still accepted.
    """
    stage = str(getattr(cfg.get("stage"), "value", cfg.get("stage")))
    if stage in ("learn", "all") and cfg.get("task"):
        check_task_name(cfg.task, "task")


# ---------------------------------------------------------------------- text for the CLI
def format_listing(lib: TaskLibrary) -> str:
    """The library's tasks as a text table (``python -m lfd stage=library library.action=list``)."""
    rows = lib.list()
    if not rows:
        return f"Task library {str(lib.path)!r}: empty. Teach a task with: python -m lfd"
    head = ("name", "version", "created (UTC)", "objects", "actions", "arms", "active")
    body = [
        (
            r.name,
            str(r.version),
            r.created[:19].replace("T", " "),
            str(r.n_objects),
            str(r.n_actions),
            ",".join(r.arms),
            "yes" if r.active else "",
        )
        for r in rows
    ]
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    lines = ["  ".join(x.ljust(w) for x, w in zip(line, widths)).rstrip() for line in (head, *body)]
    note = " (read-only)" if lib.read_only else ""
    title = f"Task library {str(lib.path)!r}{note}: {len(rows)} task version(s); matching uses the active ones"
    return title + "\n" + "\n".join(lines)


def format_task(task: Task, active: int | None = None) -> str:
    """A readable description of one task (``library.action=show``); ``active``: the name's active version."""
    labels = task.labels
    mark = "" if active is None else (" (active)" if active == task.version else f" (the active version is {active})")
    out = [f"Task {task.name!r} version {task.version}{mark}"]
    for key in ("lfd_version", "recordings", "selected"):
        if key in task.provenance:
            out.append(f"  {key}: {task.provenance[key]}")
    out.append(f"  objects ({len(task.objects)}):")
    for o in task.objects:
        seen = f" ({labels[o.name]})" if o.name in labels else ""
        out.append(
            f"    {o.name}{seen}: position {np.round(o.pose[:3], 3).tolist()} m, size {np.round(o.size, 3).tolist()} m"
        )
    for arm, m in task.arms.items():
        t = m.trajectory.t
        out.append(
            f"  arm {arm}: {m.model.n_components} Gaussians, trajectory of {len(t)} samples over "
            f"{float(t[-1] - t[0]):.2f} s"
        )
    out.append(f"  actions ({len(task.actions)}):")
    for i, a in enumerate(task.actions, start=1):
        out.append(f"    {i}. {a.arm} {a.kind} {a.object_id} [{a.start}, {a.stop})")
    return "\n".join(out)
