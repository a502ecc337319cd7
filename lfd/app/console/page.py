"""The operator console (``confirm=console``): the preview in the browser, and the green light.

A page served from this process with viser (a 3D scene, URDF meshes and GUI controls from
Python, its web client bundled in the wheel, so it works offline), on ``127.0.0.1`` behind a
one-time token (:mod:`lfd.app.console.gate`). The online phase drives it in three steps:

1. :meth:`OperatorConsole.show_match`, right after matching: the task, its version, the score,
   which stored object went to which perceived object, and the perceived boxes;
2. :meth:`OperatorConsole.show_preview`, once the preview is done: the robot moving through the
   preview on a timeline (play, pause, scrub), each arm's learned and adapted path with its
   action points labelled, each arm's phase, every predicted check with its value (a failed one a
   red row that says what went wrong, :mod:`lfd.app.console.checks`), and what Execute drives (a
   simulation or a robot); only now are **Execute** and **Reject** enabled: the page asks for
   nothing that is not decided yet;
3. :meth:`OperatorConsole.wait`: the person's click (``None`` when ``confirm.timeout_s`` passes).
   When a predicted check failed, the first click on Execute only turns it into **Execute
   anyway**, the failure stated beside it: executing a predicted failure takes a second click.
"""

from __future__ import annotations

import contextlib
import io
import os
import queue
import threading
import time
import webbrowser
from typing import Any

import numpy as np

from lfd.app.console.checks import checks_table, executor_words, failure_words
from lfd.app.console.gate import TokenGate, gated_viser_server, new_token
from lfd.app.console.scene import draw_paths, frame_index, link_visuals, wxyz
from lfd.types import ExecutionReport, ObjectObservation, Task

__all__ = ["OperatorConsole", "console_url", "open_console"]

BOX_COLOURS = ((230, 126, 34), (52, 152, 219), (155, 89, 182), (46, 204, 113), (241, 196, 15))
ROBOT_COLOUR = (190, 195, 205)
OBSTACLE_COLOUR = (110, 110, 110)


def console_url(host: str, port: int, token: str) -> str:
    """The URL the terminal prints: ``http://<host>:<port>/?token=<token>``."""
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/?token={token}"


class OperatorConsole:
    """A served console page; one per online phase.

    Parameters
    ----------
    host : str
        Where to listen; ``127.0.0.1`` (the default) keeps the console on this machine.
    port : int
        0 (the default) takes a free port.
    open_browser : bool or None
        Open the page in a browser; ``None``: when a display exists.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, open_browser: bool | None = None) -> None:
        self.gate = TokenGate(new_token())
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints its URL without the token: not that one
            self.server = gated_viser_server(host, port, self.gate)
        self.url = console_url(host, self.gate.port or port, self.gate.token)
        self.open_browser = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        if open_browser is not None:
            self.open_browser = bool(open_browser)
        self._answers: queue.Queue[str] = queue.Queue()
        self._clicks = threading.RLock()  # two clicks at once (two tabs): one decides
        self._armed = False  # Execute was clicked once on a predicted failure: the next click executes
        self._playing = threading.Event()
        self._closed = threading.Event()
        self._frames: dict[str, Any] = {}
        self._boxes: dict[str, Any] = {}
        self._report: ExecutionReport | None = None
        self._assignment: dict[str, str] = {}
        self._meshes: threading.Thread | None = None
        self._build_panel()

    # ------------------------------------------------------------------ the page's skeleton
    def _build_panel(self) -> None:
        gui, scene = self.server.gui, self.server.scene
        gui.configure_theme(control_width="large", show_share_button=False)  # no share URL: it stays local
        gui.main_panel.dock_right()
        gui.set_panel_label("lfd operator console")
        scene.set_up_direction("+z")
        scene.add_grid("/floor", width=3.0, height=3.0, cell_size=0.25, position=(0.0, 0.0, 0.0))
        self.server.initial_camera.position = (2.35, -1.45, 2.05)
        self.server.initial_camera.look_at = (0.0, 0.0, 0.6)
        self.match_text = gui.add_markdown("**Matching the perceived scene...**")
        self.status = gui.add_markdown("Preview: running; the buttons wait for its checks.")
        self.timeline = gui.add_slider("time (s)", min=0.0, max=1.0, step=0.01, initial_value=0.0, disabled=True)
        self.play = gui.add_button("Play", icon="player-play", disabled=True)
        self.phase_text = gui.add_markdown("")
        self.checks_table = gui.add_html("")
        self.target = gui.add_markdown("")
        self.execute = gui.add_button("Execute", color="green", icon="check", disabled=True)
        self.warning = gui.add_markdown("", visible=False)
        self.reject = gui.add_button("Reject", color="red", icon="x", disabled=True)
        self.outcome = gui.add_markdown("")
        self.timeline.on_update(lambda _: self._show_frame(self._frame_at(float(self.timeline.value))))
        self.play.on_click(lambda _: self._toggle_play())
        self.execute.on_click(lambda _: self._execute_clicked())
        self.reject.on_click(lambda _: self._answer("rejected"))

    def announce(self) -> None:
        """Print the one line ``console: <url>`` and open the page where a display exists."""
        print(f"console: {self.url}", flush=True)
        if self.open_browser:
            with contextlib.suppress(Exception):
                webbrowser.open(self.url)

    # ------------------------------------------------------------------ step 1: the match
    def show_match(self, task: Task, score: float, assignment: dict[str, str], scene: list[ObjectObservation]) -> None:
        """The matched task and the perceived boxes, each labelled with its name."""
        rows = "\n".join(f"| {label} | {seen} |" for label, seen in sorted(assignment.items()))
        self.match_text.content = (
            f"### Task `{task.name}` v{task.version}\nmatch score **{score:.3f}**\n\n"
            f"| stored object | perceived |\n|---|---|\n{rows}"
        )
        self._assignment = dict(assignment)
        if scene:  # the table's top, under the boxes: the floor of the view
            top = min(float(b.pose[2]) - float(b.size[2]) / 2 for b in scene)
            self.server.scene.add_grid("/floor", width=3.0, height=3.0, cell_size=0.25, position=(0.0, 0.0, top))
            centre = np.mean([b.pose[:3] for b in scene], axis=0)
            self.server.initial_camera.look_at = tuple(float(v) for v in centre)
            self.server.initial_camera.position = tuple(float(v) for v in centre + np.array([1.2, -1.0, 0.8]))
        for k, box in enumerate(scene):
            self._boxes[box.name] = self.server.scene.add_box(
                f"/boxes/{box.name}",
                color=BOX_COLOURS[k % len(BOX_COLOURS)],
                dimensions=tuple(float(v) for v in box.size),
                position=tuple(float(v) for v in box.pose[:3]),
                wxyz=wxyz(box.pose),
            )
            self.server.scene.add_label(
                f"/boxes/{box.name}/label", box.name, position=(0.0, 0.0, float(box.size[2]) / 2 + 0.05)
            )

    def show_obstacles(self, obstacles: tuple[ObjectObservation, ...]) -> None:
        for box in obstacles:
            self.server.scene.add_box(
                f"/obstacles/{box.name}",
                color=OBSTACLE_COLOUR,
                dimensions=tuple(float(v) for v in box.size),
                position=tuple(float(v) for v in box.pose[:3]),
                wxyz=wxyz(box.pose),
                opacity=0.6,
            )

    # ------------------------------------------------------------------ step 2: the preview
    def show_preview(self, task: Task, report: ExecutionReport, executor: str | None = None) -> None:
        """The robot on a timeline, the paths, the predicted checks; then the buttons are enabled.

        Parameters
        ----------
        task, report : Task, ExecutionReport
            The matched task and its preview.
        executor : str or None
            The executor's name (``executor.name``: ``pybullet``, ``dryrun``, or a robot's): the page
            says whether Execute drives a simulation or a robot; ``None``: it says to treat it as a robot.
        """
        self._report = report
        self._draw_robot(report)
        draw_paths(self.server.scene, task, report, self._assignment)
        times = report.frame_times if report.frame_times is not None else np.zeros(1)
        self.timeline.max = float(times[-1]) if len(times) else 1.0
        self.timeline.step = float(np.median(np.diff(times))) if len(times) > 1 else 0.1
        self.timeline.disabled = self.play.disabled = False
        verdict = "**succeed**" if report.success else f"**FAIL** ({', '.join(report.failed)})"
        self.checks_table.content = checks_table(report)
        self.target.content = executor_words(executor)
        self.status.content = f"Preview: the task is predicted to {verdict}. Scrub or play it, then decide."
        self._show_frame(0)
        self.execute.disabled = self.reject.disabled = False

    def _draw_robot(self, report: ExecutionReport) -> None:
        """Every link's frame now; its meshes from a thread (reading them takes 0.5 s): the question need not wait."""
        scene = self.server.scene
        for link in report.link_tracks:
            self._frames[link] = scene.add_frame(f"/robot/{link}", show_axes=False)
        self._meshes = threading.Thread(target=self._draw_meshes, args=(report.robot_description,), daemon=True)
        self._meshes.start()
        for arm in report.arm_tracks:  # the tool, also where no robot model is reported (executor=dryrun)
            self._frames[f"tool:{arm}"] = scene.add_frame(f"/tools/{arm}", axes_length=0.08, axes_radius=0.006)

    def _draw_meshes(self, urdf: str) -> None:
        for k, visual in enumerate(link_visuals(urdf) if urdf else []):
            if visual.link in self._frames and not self._closed.is_set():  # each link's meshes move with its frame
                self.server.scene.add_mesh_simple(
                    f"/robot/{visual.link}/visual_{k}", visual.vertices, visual.faces, color=ROBOT_COLOUR
                )

    def _frame_at(self, t: float) -> int:
        return frame_index(self._report.frame_times if self._report is not None else None, t)

    def _show_frame(self, i: int) -> None:
        report = self._report
        if report is None:
            return
        with self.server.atomic():
            for link, track in report.link_tracks.items():
                if i < len(track):
                    self._frames[link].position, self._frames[link].wxyz = tuple(track[i, :3]), wxyz(track[i])
            for arm, track in report.arm_tracks.items():
                tool = self._frames.get(f"tool:{arm}")
                if tool is not None and i < len(track):
                    tool.position, tool.wxyz = tuple(track[i, :3]), wxyz(track[i])
            for name, track in report.object_tracks.items():
                if name in self._boxes and i < len(track):
                    self._boxes[name].position, self._boxes[name].wxyz = tuple(track[i, :3]), wxyz(track[i])
        phases = report.phases[i] if i < len(report.phases) else {}
        t = float(report.frame_times[i]) if report.frame_times is not None and len(report.frame_times) else 0.0
        self.phase_text.content = f"**t = {t:.2f} s** · " + " · ".join(f"{a}: {p}" for a, p in phases.items())

    def _toggle_play(self) -> None:
        if self._playing.is_set():
            self._playing.clear()
            return
        self._playing.set()
        threading.Thread(target=self._play_loop, daemon=True).start()

    def _play_loop(self) -> None:
        self.play.label = "Pause"
        step = float(self.timeline.step)
        if float(self.timeline.value) >= float(self.timeline.max) - step:
            self.timeline.value = 0.0
        while self._playing.is_set() and not self._closed.is_set():
            value = float(self.timeline.value) + step
            if value > float(self.timeline.max):
                break
            self.timeline.value = value  # on_update shows the frame
            time.sleep(step)
        self._playing.clear()
        self.play.label = "Play"

    # ------------------------------------------------------------------ step 3: the decision
    def _execute_clicked(self) -> None:
        """Execute: at once when every predicted check passed; else the first click asks for a second one."""
        with self._clicks:
            report = self._report
            if self.execute.disabled or report is None or report.success or self._armed:
                self._answer("accepted")
                return
            self._armed = True
            self.execute.label, self.execute.color, self.execute.icon = "Execute anyway", "orange", "alert-triangle"
            self.warning.content = (
                f"**Predicted to fail**: {failure_words(report)}. Click **Execute anyway** to execute it "
                "regardless, or **Reject** to execute nothing."
            )
            self.warning.visible = True

    def _answer(self, decision: str) -> None:
        with self._clicks:
            if not self.execute.disabled:  # the first click decides
                self.execute.disabled = self.reject.disabled = True
                self._answers.put(decision)

    def wait(self, timeout_s: float | None = None) -> str | None:
        """``"accepted"`` (Execute) or ``"rejected"`` (Reject); ``None`` when ``timeout_s`` passes first."""
        deadline = None if timeout_s is None else time.monotonic() + float(timeout_s)
        while deadline is None or time.monotonic() < deadline:
            left = 0.25 if deadline is None else min(0.25, max(0.0, deadline - time.monotonic()))
            try:  # short waits: Ctrl-C on the terminal is answered at once
                return self._answers.get(timeout=left)
            except queue.Empty:
                continue
        self.execute.disabled = self.reject.disabled = True
        return None

    def say(self, text: str) -> None:
        """Show ``text`` (markdown) under the buttons: the decision, the execution, what to do next."""
        self.outcome.content = text

    def close(self, linger_s: float = 0.5) -> None:
        """Stop serving; the page keeps its last state, told that the run has ended (``linger_s`` to send it)."""
        if self._meshes is not None:
            self._meshes.join(timeout=10)
        self._closed.set()
        self._playing.clear()
        self.execute.disabled = self.reject.disabled = True
        self.outcome.content += "\n\n*The run has ended: this page no longer updates.*"
        self.server.flush()
        time.sleep(linger_s)
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


def open_console(confirm_cfg: Any) -> OperatorConsole:
    """The console of ``confirm=console`` (``confirm.host``, ``confirm.port``, ``confirm.open_browser``), announced."""
    from lfd.app.console.settings import console_settings

    host, port, open_browser = console_settings(confirm_cfg)
    console = OperatorConsole(host, port, open_browser)
    console.announce()
    return console
