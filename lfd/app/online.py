"""The online phase of a run (paper section 4), top-down.

    perceive (objects and scene.obstacles) ─► match ─► preview ─► confirm ─► execute

The preview is where the obstacles count: the executor bends the reproduction
around them and checks ``no_collision`` (:mod:`lfd.online.avoidance`). When no
collision-free path exists, the run stops after the preview with an error that
says why, and nothing is executed. A rejection, or a failed execution, offers
the two ways on: more whole demonstrations, or one corrective demonstration of
the part that went wrong (``stage=correct``). A failed execution, and a predicted
failure that no person agreed to execute, end the run with exit status 4 (the task
was not done); a person's rejection is a decision, and ends it with 0.
"""

from __future__ import annotations

import inspect
import time
from typing import Any

from lfd.app.config import stage_params
from lfd.app.console.checks import failure_words
from lfd.app.figures.preview_video import VIDEO_FILE, BackgroundVideo, renders_frames
from lfd.app.run import Run
from lfd.app.steps import match_scene, perceive, play
from lfd.app.stopping import EXIT_NOT_DONE
from lfd.errors import DataError, StageUnavailableError
from lfd.stages import Executor, ScenePerception
from lfd.steps import progress_of, step
from lfd.types import Perceived

__all__ = ["RELEARN_HINT", "online", "perceive_scene"]

RELEARN_HINT = (
    "To improve the task, record more demonstrations and relearn:\n"
    "  python -m lfd stage=acquire        # appends new teachers to the recordings store\n"
    "  python -m lfd stage=learn          # relearns; the library keeps the earlier version"
)


def perceive_scene(seed: int, perception: ScenePerception) -> Perceived:
    """The perceived objects, the obstacles (``scene.obstacles``, as boxes), and what the camera saw."""
    from lfd.app.perceived import perception_record

    scene = perceive(seed, perception).scene
    record = perception_record(perception, scene, seed)
    return Perceived(scene, tuple(perception.perceive_obstacles(seed=seed)), record)


def _accepts_obstacles(method: Any) -> bool:
    try:
        return "obstacles" in inspect.signature(method).parameters
    except (TypeError, ValueError):
        return False


def online(run: Run) -> int:
    """Perceive, match, preview, ask for the green light, execute; return the exit status."""
    from lfd.app.console.confirm import confirm_choice

    choice = confirm_choice(run.cfg)
    started = time.perf_counter()
    seen = step(
        run.hook,
        "perceive",
        perceive_scene,
        seed=int(run.cfg.seed),
        perception=run.build("scene"),
    )
    scene, obstacles = seen.scene, seen.obstacles
    matched = step(run.hook, "match", match_scene, scene=scene, library_path=run.library_path)
    task = matched.task
    summary: dict[str, Any] = {
        "task": task.name,
        "version": task.version,
        "score": matched.score,
        "assignment": matched.assignment,
    }
    if obstacles:
        summary["obstacles"] = [o.name for o in obstacles]
    from lfd.app.perceived import summary_keys

    summary.update(summary_keys(seen.perception))  # online.perceived, online.perception.<object>.*
    run.summary.online = summary
    console = _open_console(run, choice, matched, scene, obstacles)
    try:
        return _preview_and_decide(run, choice, started, matched, scene, obstacles, summary, console)
    except Exception as exc:  # the page says why nothing is asked (no collision-free path, ...)
        if console is not None:
            console.say(f"**The run stopped**: {exc}")
        raise
    finally:
        if console is not None:
            console.close()


def _open_console(run: Run, choice: str, matched: Any, scene: Any, obstacles: Any) -> Any:
    """``confirm=console``: the console's page, showing the match and the perceived boxes while the preview runs."""
    if choice != "console":
        return None
    from lfd.app.console.page import open_console

    console = open_console(run.cfg.confirm)
    console.show_match(matched.task, matched.score, matched.assignment, list(scene))
    console.show_obstacles(obstacles)
    return console


def _preview_and_decide(
    run: Run, choice: str, started: float, matched: Any, scene: Any, obstacles: Any, summary: dict, console: Any
) -> int:
    """Preview the matched task, ask for the green light, execute; the exit status."""
    task = matched.task
    executor: Executor = run.build("executor")
    background = renders_frames(executor)  # frames later, in a child process: the checks come first
    if background:
        executor.set_params(render=False)
    extra: dict[str, Any] = {}
    if obstacles:
        if not _accepts_obstacles(executor.preview):
            raise StageUnavailableError(
                f"scene.obstacles lists {len(obstacles)} obstacle(s), but executor={run.cfg.executor.name} cannot "
                "avoid obstacles (its preview takes no obstacles argument): expected an executor that does, "
                "such as executor=pybullet or executor=dryrun. Use one of them, or remove scene.obstacles."
            )
        extra["obstacles"] = obstacles
    preview = step(
        run.hook,
        "preview",
        play,
        task=task,
        scene=scene,
        action=executor.preview,
        progress=progress_of(run.hook, "preview"),
        **extra,
    ).report
    summary["predicted_success"] = bool(preview.success)
    summary["predicted_checks"] = dict(preview.checks)
    if "avoidance" in preview.details:
        summary["avoidance"] = {
            arm: {k: v for k, v in a.items() if k not in ("learned_path", "path")}
            for arm, a in preview.details["avoidance"].items()
        }
    if preview.details.get("infeasible"):
        summary["decision"] = "not asked"
        raise DataError(
            f"No collision-free path for task {task.name!r} v{task.version} around the obstacles "
            f"{[o.name for o in obstacles]}: {preview.details['infeasible']}. Nothing was executed. Expected a "
            "deformation within the executor's limits: move the obstacle, lower executor.clearance_m, raise "
            "executor.max_deviation_m, or show a demonstration that goes around it (stage=correct)."
        )
    video = None
    if background:
        name, params = stage_params(run.cfg.executor, "executor")
        video = BackgroundVideo(run.run_dir, name, params, task, scene, obstacles, preview.frame_times)
        summary["animation"] = str(video.path)
        print(f"preview video: rendering in the background into {video.path}")
    elif preview.frames is not None and len(preview.frames):
        from lfd.app.figures.animation import save_animation

        summary["animation"] = str(save_animation(run.run_dir / VIDEO_FILE, preview.frames, preview.frame_times))
    if console is not None:
        console.show_preview(task, preview, executor=run.cfg.executor.name)
    try:
        status = _ask_and_execute(run, choice, started, task, scene, extra, executor, preview, summary, console)
    except BaseException:  # an error or Ctrl-C: the video is not worth the wait
        if video is not None:
            video.stop()
            summary.pop("animation", None)
        raise
    if video is not None:
        _finish_video(video, summary)
    return status


def _finish_video(video: BackgroundVideo, summary: dict[str, Any]) -> None:
    """Wait for the preview's video at the end of the run; say where it is, or that it could not be made."""
    if video.wait() is None:
        summary.pop("animation", None)
        print(f"preview video: could not be rendered into {video.path} (see lfd.log)")
        return
    print(f"preview video: {video.path} ({time.perf_counter() - video.started:.1f} s after the preview)")


def _ask_and_execute(
    run: Run,
    choice: Any,
    started: float,
    task: Any,
    scene: Any,
    extra: dict[str, Any],
    executor: Executor,
    preview: Any,
    summary: dict[str, Any],
    console: Any = None,
) -> int:
    """The green light, then the execution; the exit status."""
    from lfd.app.commands.correct import correction_hint
    from lfd.app.console.confirm import decide

    print(
        f"preview: task {task.name!r} v{task.version} (match score {summary['score']:.3f}) is predicted to "
        + ("succeed" if preview.success else "fail: " + failure_words(preview))
    )
    files = (summary["animation"],) if "animation" in summary else ()
    options = run.cfg.confirm if hasattr(run.cfg.confirm, "get") else {}
    summary["seconds_to_question"] = round(time.perf_counter() - started, 3)  # the checks are in: ask now
    decided = step(
        run.hook,
        "confirm",
        decide,
        choice=choice,
        report=preview,
        task=task.name,
        files=files,
        timeout_s=options.get("timeout_s"),
        console=console,
        allow_predicted_failure=bool(options.get("allow_predicted_failure", False)),
    )
    decision = decided.decision
    summary.update(
        decision=decision,
        decision_by=decided.decided_by,
        seconds_to_decision=round(time.perf_counter() - started, 3),
        seconds_asking=decided.seconds,
        decided_at=decided.decided_at,
    )
    if decided.refused:  # no person agreed to a predicted failure: the task was not done
        summary.update(success=False, refused=decided.refused)
        print(correction_hint(task, list(preview.failed), preview.details))
        if console is not None:
            console.say(f"**Not executed**: {decided.refused}.")
        return EXIT_NOT_DONE
    if decision == "rejected":
        summary["success"] = False
        hint = correction_hint(task, list(preview.failed), preview.details)
        print("The human did not give the green light; nothing was executed.\n" + RELEARN_HINT + "\n" + hint)
        if console is not None:
            console.say(f"**Rejected**: nothing was executed.\n\n```\n{RELEARN_HINT}\n{hint}\n```")
        return 0
    if console is not None:
        console.say("**Executing...**")
    report = step(
        run.hook,
        "execute",
        play,
        task=task,
        scene=scene,
        action=executor.execute,
        progress=progress_of(run.hook, "execute"),
        **extra,
    ).report
    summary.update(success=bool(report.success), checks=dict(report.checks), details=report.details)
    if console is not None:
        verdict = "succeeded" if report.success else f"failed: {', '.join(report.failed)}"
        console.say(f"**Executed**: the task {verdict}.")
    if not report.success:
        hint = correction_hint(task, list(report.failed), report.details)
        print(f"execution failed: {', '.join(report.failed)}\n" + RELEARN_HINT + "\n" + hint)
        return EXIT_NOT_DONE
    return 0
