"""The preview's video, rendered in a background process while the person decides.

The checks of a preview need the simulation, not its pictures: rendering 640x480 frames takes
most of a rendering preview's time (8 of 9.6 s on the simulated cell). So the online phase
previews without frames, asks for the green light at once, and a second process plays the same
preview (the simulation is deterministic) with frames and overlays and writes ``preview.gif``.
The run waits for it only at its end, after the execution.

The child process is started with ``spawn`` (a fork would copy the parent's pybullet clients)
and gets the executor's name and parameters, the task and the scene: lfd's own objects, handed
from one lfd process to another.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lfd.types import ObjectObservation, Task

__all__ = ["VIDEO_FILE", "renders_frames", "BackgroundVideo"]

VIDEO_FILE = "preview.gif"


def renders_frames(executor: Any) -> bool:
    """Whether ``executor`` renders preview frames that can move to the background (its ``render`` parameter)."""
    try:
        return bool(executor.get_params().get("render", False))
    except AttributeError:
        return False


def _render(
    name: str,
    params: dict[str, Any],
    task: Task,
    scene: Sequence[ObjectObservation],
    obstacles: Sequence[ObjectObservation],
    path: str,
) -> None:
    """The child process: the preview again, with frames, saved as the animation ``path``."""
    import lfd
    from lfd.app.animation import save_animation

    executor = lfd.create("executor", name, **{**params, "render": True})
    try:
        extra = {"obstacles": tuple(obstacles)} if obstacles else {}
        report = executor.preview(task, list(scene), **extra)
    finally:
        close = getattr(executor, "close", None)
        if close is not None:
            close()
    if report.frames is not None and len(report.frames):
        save_animation(Path(path), report.frames, report.frame_times)


class BackgroundVideo:
    """One rendering of the preview's animation into ``run_dir / VIDEO_FILE``, in a child process."""

    def __init__(
        self,
        run_dir: Path,
        name: str,
        params: dict[str, Any],
        task: Task,
        scene: Sequence[ObjectObservation],
        obstacles: Sequence[ObjectObservation] = (),
    ) -> None:
        self.path = Path(run_dir) / VIDEO_FILE
        context = multiprocessing.get_context("spawn")
        args = (name, params, task, tuple(scene), tuple(obstacles), str(self.path))
        self._process = context.Process(target=_render, args=args, name="lfd-preview-video", daemon=True)
        self.started = time.perf_counter()
        self._process.start()

    def wait(self, timeout_s: float | None = None) -> Path | None:
        """Wait for the rendering; the animation's path, or None if it could not be made (or is still running)."""
        self._process.join(timeout_s)
        if self._process.is_alive():
            return None
        return self.path if self._process.exitcode == 0 and self.path.is_file() else None

    def stop(self) -> None:
        """End the rendering now (an interrupted run)."""
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(5.0)
