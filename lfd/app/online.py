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

The phase fills ``summary.json``'s ``online`` as it goes, a typed
:class:`~lfd.app.online_summary.OnlineSummary`. With ``confirm=console`` the operator
console is an observer of its steps (:mod:`lfd.app.console.observer`), as the run log is;
the phase hands its page only to the green light, which waits for the click.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

from lfd.app.config import stage_params
from lfd.app.console.checks import failure_words
from lfd.app.figures.preview_video import VIDEO_FILE, BackgroundVideo, renders_frames
from lfd.app.online_summary import ArmAvoidance, MatchedTask, OnlineSummary, Unmatched
from lfd.app.run import Run
from lfd.app.steps import match_scene, perceive, play
from lfd.app.stopping import EXIT_NOT_DONE
from lfd.errors import DataError, NoMatchError
from lfd.stages import Executor, ScenePerception
from lfd.steps import progress_of, step
from lfd.types import ExecutionReport, ObjectObservation, Perceived

__all__ = ["online", "perceive_scene"]


def perceive_scene(seed: int, perception: ScenePerception) -> Perceived:
    """The perceived objects, the obstacles (``scene.obstacles``, as boxes), and what the camera saw."""
    from lfd.app.perceived import perception_record

    scene = perceive(seed, perception).scene
    record = perception_record(perception, scene, seed)
    return Perceived(scene, tuple(perception.perceive_obstacles(seed=seed)), record)


def online(run: Run) -> int:
    """Perceive, match, preview, ask for the green light, execute; return the exit status."""
    from lfd.app.console.confirm import confirm_choice

    choice = confirm_choice(run.cfg)
    with _console(run, choice) as page:
        return _Phase(run, choice, page).perform()


@contextlib.contextmanager
def _console(run: Run, choice: str) -> Iterator[Any]:
    """``confirm=console``: the console, observing the phase's steps; its page is what the green light asks."""
    if choice != "console":
        yield None
        return
    from lfd.app.console.observer import ConsoleObserver
    from lfd.app.console.page import open_console

    page = open_console(run.cfg.confirm)
    with ConsoleObserver(page, str(run.cfg.executor.name)) as console, run.observed_by(console):
        yield console.page


class _Phase:
    """One online phase: the run, the green light's choice and page, what was matched, and the summary."""

    summary: OnlineSummary

    def __init__(self, run: Run, choice: str, page: Any) -> None:
        self.run, self.choice, self.page = run, choice, page
        self.started = time.perf_counter()

    def perform(self) -> int:
        """Perceive, match, preview, then the green light and the execution; the exit status."""
        run = self.run
        seen = step(run.hook, "perceive", perceive_scene, seed=int(run.cfg.seed), perception=run.build("scene"))
        workspace = run.build("executor").workspace()  # where the robot reaches: matching refuses beyond it
        try:
            matched = step(
                run.hook, "match", match_scene, scene=seen.scene, library_path=run.library_path, workspace=workspace
            )
        except NoMatchError as exc:  # exit status 3: online.match_why says what was compared, or why refused
            run.summary.online = Unmatched(exc.why)
            raise
        self.task, self.scene, self.obstacles = matched.task, seen.scene, seen.obstacles
        self.summary = OnlineSummary(MatchedTask.of(matched), obstacles=[o.name for o in self.obstacles] or None)
        from lfd.app.perceived import summary_keys

        perceived = summary_keys(seen.perception)  # online.perceived, online.perception.<object>.*
        self.summary.perceived, self.summary.perception = perceived.get("perceived"), perceived.get("perception")
        run.summary.online = self.summary
        executor: Executor = run.build("executor")
        background = renders_frames(executor)  # frames later, in a child process: the checks come first
        if background:
            executor.set_params(render=False)
        extra = self._obstacles_for(executor)
        preview = self._preview(executor, extra)
        video = None
        if background:
            video = self._video(preview)
        else:
            self._animation(preview)
        try:
            status = self._ask_and_execute(executor, preview, extra)
        except BaseException:  # an error or Ctrl-C: the video is not worth the wait
            if video is not None:
                video.stop()
                self.summary.animation = None
            raise
        if video is not None:
            _finish_video(video, self.summary)
        return status

    def _obstacles_for(self, executor: Executor) -> dict[str, tuple[ObjectObservation, ...]]:
        """The executor's ``obstacles`` argument, when ``scene.obstacles`` lists any."""
        # every executor takes them (lfd.stages.Executor's contract)
        return {"obstacles": self.obstacles} if self.obstacles else {}

    def _preview(self, executor: Executor, extra: dict[str, Any]) -> ExecutionReport:
        """The task played in the virtual environment; no collision-free path stops the run here."""
        hook, task, s = self.run.hook, self.task, self.summary
        preview = step(
            hook,
            "preview",
            play,
            task=task,
            scene=self.scene,
            action=executor.preview,
            progress=progress_of(hook, "preview"),
            **extra,
        ).report
        s.predicted_success, s.predicted_checks = bool(preview.success), dict(preview.checks)
        if "avoidance" in preview.details:
            s.avoidance = {arm: ArmAvoidance.from_details(a) for arm, a in preview.details["avoidance"].items()}
        if preview.details.get("infeasible"):
            s.decision = "not asked"
            raise DataError(
                f"No collision-free path for task {task.name!r} v{task.version} around the obstacles "
                f"{[o.name for o in self.obstacles]}: {preview.details['infeasible']}. Nothing was executed. Expected "
                "a deformation within the executor's limits: move the obstacle, lower executor.clearance_m, raise "
                "executor.max_deviation_m, or show a demonstration that goes around it (stage=correct)."
            )
        return preview

    def _video(self, preview: ExecutionReport) -> BackgroundVideo:
        """The preview played again with frames in a child process, into ``preview.gif``, while the person decides."""
        name, params = stage_params(self.run.cfg.executor, "executor")
        frame_times = preview.frame_times
        video = BackgroundVideo(self.run.run_dir, name, params, self.task, self.scene, self.obstacles, frame_times)
        self.summary.animation = str(video.path)
        print(f"preview video: rendering in the background into {video.path}")
        return video

    def _animation(self, preview: ExecutionReport) -> None:
        """``preview.gif`` from the frames the preview rendered itself, if it did."""
        if preview.frames is not None and len(preview.frames):
            from lfd.app.figures.animation import save_animation

            path = save_animation(self.run.run_dir / VIDEO_FILE, preview.frames, preview.frame_times)
            self.summary.animation = str(path)

    def _ask_and_execute(self, executor: Executor, preview: ExecutionReport, extra: dict[str, Any]) -> int:
        """The green light, then the execution; the exit status."""
        from lfd.app.commands.correct import RELEARN_HINT, correction_hint
        from lfd.app.console.confirm import decide

        hook, task, s = self.run.hook, self.task, self.summary
        print(
            f"preview: task {task.name!r} v{task.version} (match score {s.matched.score:.3f}) is predicted to "
            + ("succeed" if preview.success else "fail: " + failure_words(preview))
        )
        options = self.run.cfg.confirm if hasattr(self.run.cfg.confirm, "get") else {}
        s.seconds_to_question = round(time.perf_counter() - self.started, 3)  # the checks are in: ask now
        decided = step(
            hook,
            "confirm",
            decide,
            choice=self.choice,
            report=preview,
            task=task.name,
            files=(s.animation,) if s.animation is not None else (),
            timeout_s=options.get("timeout_s"),
            console=self.page,
            allow_predicted_failure=bool(options.get("allow_predicted_failure", False)),
        )
        s.decision, s.decision_by = decided.decision, decided.decided_by
        s.seconds_to_decision = round(time.perf_counter() - self.started, 3)
        s.seconds_asking, s.decided_at = decided.seconds, decided.decided_at
        if decided.refused:  # no person agreed to a predicted failure: the task was not done
            s.success, s.refused = False, decided.refused
            print(correction_hint(task, list(preview.failed), preview.details))
            return EXIT_NOT_DONE
        if decided.decision == "rejected":
            s.success = False
            hint = correction_hint(task, list(preview.failed), preview.details)
            print("The human did not give the green light; nothing was executed.\n" + RELEARN_HINT + "\n" + hint)
            return 0
        report = step(
            hook,
            "execute",
            play,
            task=task,
            scene=self.scene,
            action=executor.execute,
            progress=progress_of(hook, "execute"),
            **extra,
        ).report
        s.success, s.checks, s.details = bool(report.success), dict(report.checks), report.details
        if not report.success:
            hint = correction_hint(task, list(report.failed), report.details)
            print(f"execution failed: {', '.join(report.failed)}\n" + RELEARN_HINT + "\n" + hint)
            return EXIT_NOT_DONE
        return 0


def _finish_video(video: BackgroundVideo, summary: OnlineSummary) -> None:
    """Wait for the preview's video at the end of the run; say where it is, or that it could not be made."""
    if video.wait() is None:
        summary.animation = None
        print(f"preview video: could not be rendered into {video.path} (see lfd.log)")
        return
    print(f"preview video: {video.path} ({time.perf_counter() - video.started:.1f} s after the preview)")
