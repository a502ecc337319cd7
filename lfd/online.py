"""The online working phase (paper section 4): perceive, match, preview, confirm, execute."""

from __future__ import annotations

import sys
from typing import Any

from lfd.errors import StageUnavailableError
from lfd.flows import Context, build
from lfd.pipeline import run_stage
from lfd.types import ExecutionReport

CONFIRM_CHOICES = ("auto", "ask", "yes", "no")
RELEARN_HINT = (
    "To improve the task, record more demonstrations and relearn:\n"
    "  python -m lfd stage=acquire        # appends new teachers to the recordings store\n"
    "  python -m lfd stage=learn          # relearns; the library keeps the earlier version"
)


def confirm(choice: str, report: ExecutionReport, task: str, ask: Any = input, tty: bool | None = None) -> str:
    """The human's green light: ``"accepted"`` or ``"rejected"``.

    ``auto`` (the default) asks on a terminal and accepts in a non-interactive run,
    so that ``python -m lfd`` completes in CI; ``ask`` insists on a terminal.
    """
    if choice not in CONFIRM_CHOICES:
        raise StageUnavailableError(
            f"Unknown executor.confirm={choice!r}: expected one of {list(CONFIRM_CHOICES)}. "
            "Use executor.confirm=ask to be asked, yes or no to decide in advance."
        )
    if choice in ("yes", "no"):
        return "accepted" if choice == "yes" else "rejected"
    interactive = sys.stdin.isatty() if tty is None else tty
    if not interactive:
        if choice == "ask":
            raise StageUnavailableError(
                "executor.confirm=ask needs a terminal to ask for the green light, but standard input is "
                "not a terminal. Run it in a terminal, or decide in advance with executor.confirm=yes or no."
            )
        return "accepted"
    outcome = "succeed" if report.success else f"FAIL ({', '.join(report.failed)})"
    answer = ask(f"The preview predicts that task {task!r} will {outcome}. Execute it? [y/N] ")
    return "accepted" if answer.strip().lower() in ("y", "yes") else "rejected"


def online_stage(ctx: Context) -> int:
    """Run the online phase; return the process exit status (0 = executed or rejected)."""
    from lfd.library import TaskLibrary

    cfg = ctx.cfg
    perception = build(cfg, "scene")
    scene = run_stage(ctx.hook, "scene", {}, lambda: {"scene": tuple(perception.perceive(seed=int(cfg.seed)))})["scene"]
    with TaskLibrary(ctx.library_path) as lib:
        result = run_stage(ctx.hook, "match", {"scene": scene}, lambda: _match(lib, scene))
        task = lib.get(result["task"], result.get("version"))
    online: dict[str, Any] = {"task": task.name, "version": task.version, "score": result["score"],
                              "assignment": result["assignment"]}
    ctx.summary["online"] = online
    executor = build(cfg, "executor")
    preview = ctx.timed("preview", lambda: run_stage(
        ctx.hook, "preview", {"task": task.name}, lambda: {"report": executor.preview(task, scene)})["report"])
    online["predicted_success"] = bool(preview.success)
    online["predicted_checks"] = dict(preview.checks)
    if preview.frames is not None and len(preview.frames):
        from lfd.animation import save_animation

        online["animation"] = str(save_animation(ctx.run_dir / "preview.gif", preview.frames, preview.frame_times))
    print(f"preview: task {task.name!r} v{task.version} (match score {result['score']:.3f}) is predicted to "
          + ("succeed" if preview.success else f"fail: {', '.join(preview.failed)}"))
    choice = str(cfg.executor.get("confirm", "auto"))
    decision = run_stage(ctx.hook, "confirm", {"choice": choice},
                         lambda: {"decision": confirm(choice, preview, task.name)})["decision"]
    online["decision"] = decision
    if decision == "rejected":
        online["success"] = False
        print("The human did not give the green light; nothing was executed.\n" + RELEARN_HINT)
        return 0
    report = ctx.timed("execute", lambda: run_stage(
        ctx.hook, "execute", {"task": task.name}, lambda: {"report": executor.execute(task, scene)})["report"])
    online["success"] = bool(report.success)
    online["checks"] = dict(report.checks)
    online["details"] = report.details
    if not report.success:
        print(f"execution failed: {', '.join(report.failed)}\n" + RELEARN_HINT)
    return 0


def _match(lib: Any, scene: Any) -> dict[str, Any]:
    import dataclasses

    match = lib.match(scene)
    return {"task": match.task, "version": match.version, "score": float(match.score),
            "assignment": dict(match.assignment),
            "candidates": [dataclasses.asdict(c) if dataclasses.is_dataclass(c) else c for c in match.candidates]}
