"""``python -m lfd stage=library library.action=list|show|delete``: manage the Task Robot Library."""

from __future__ import annotations

from typing import Any

from lfd.errors import LibraryError


def library_command(ctx: Any) -> int:
    """List, show or delete tasks of the library at ``paths.library``."""
    from lfd.library import TaskLibrary, format_listing, format_task

    cfg = ctx.cfg.library
    action = cfg.action.value if hasattr(cfg.action, "value") else str(cfg.action)
    if not ctx.library_path.exists():
        raise LibraryError(
            f"No task library at {ctx.library_path}: expected a library file written by a learn stage, "
            "received a path that does not exist. Run `python -m lfd` (or stage=learn) first, "
            "or point paths.library at an existing library."
        )
    with TaskLibrary(ctx.library_path) as lib:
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
                print(f"deleted task {cfg.task!r} ({which}) from {ctx.library_path}")
    ctx.summary["library"] = {"action": action, "task": cfg.task, "version": cfg.version}
    return 0
