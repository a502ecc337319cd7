"""``python -m lfd stage=library library.action=list|show|delete``: manage the Task Robot Library."""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.errors import LibraryError
from lfd.io.library import TaskLibrary
from lfd.types import Task

__all__ = ["library_command", "format_listing", "format_task"]


def library_command(run: Any) -> int:
    """List, show or delete tasks of the library at ``paths.library``."""
    cfg = run.cfg.library
    action = cfg.action.value if hasattr(cfg.action, "value") else str(cfg.action)
    if not run.library_path.exists():
        raise LibraryError(
            f"No task library at {run.library_path}: expected a library file written by a learn stage, "
            "received a path that does not exist. Run `python -m lfd` (or stage=learn) first, "
            "or point paths.library at an existing library."
        )
    with TaskLibrary(run.library_path) as lib:
        if action == "list":
            print(format_listing(lib))
        elif action in ("show", "delete"):
            if not cfg.task:
                raise LibraryError(
                    f"library.action={action} needs a task name: expected library.task=<name>, received none. "
                    "List the tasks with stage=library library.action=list."
                )
            if action == "show":
                print(format_task(lib.get(cfg.task, cfg.version)))
            else:
                lib.delete(cfg.task, cfg.version)
                which = f"version {cfg.version}" if cfg.version is not None else "all versions"
                print(f"deleted task {cfg.task!r} ({which}) from {run.library_path}")
    run.summary.library = {"action": action, "task": cfg.task, "version": cfg.version}
    return 0


# ---------------------------------------------------------------------- text for the CLI
def format_listing(lib: TaskLibrary) -> str:
    """The library's tasks as a text table (``python -m lfd stage=library library.action=list``)."""
    rows = lib.list()
    if not rows:
        return f"Task library {str(lib.path)!r}: empty. Teach a task with: python -m lfd"
    head = ("name", "version", "created (UTC)", "objects", "actions", "arms")
    body = [
        (r.name, str(r.version), r.created[:19].replace("T", " "), str(r.n_objects), str(r.n_actions), ",".join(r.arms))
        for r in rows
    ]
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    lines = ["  ".join(x.ljust(w) for x, w in zip(line, widths)).rstrip() for line in (head, *body)]
    return f"Task library {str(lib.path)!r}: {len(rows)} task version(s)\n" + "\n".join(lines)


def format_task(task: Task) -> str:
    """A readable description of one task (``library.action=show``)."""
    labels = task.labels
    out = [f"Task {task.name!r} version {task.version}"]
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
