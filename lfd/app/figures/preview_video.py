"""The preview's video, rendered in a background process while the person decides.

The checks of a preview need the simulation, not its pictures: rendering 640x480 frames takes
most of a rendering preview's time (8 of 9.6 s on the simulated cell). So the online phase
previews without frames, asks for the green light at once, and a second process plays the same
preview (the simulation is deterministic) with frames and overlays and writes ``preview.gif``.
The run waits for it only at its end, after the execution.

The rendering is shared among child processes, one per core (each simulates the whole preview,
which is quick, and renders every n-th frame, which is not). They are started with ``spawn``
(a fork would copy the parent's pybullet clients) and get the executor's name and parameters,
the task and the scene: lfd's own objects, handed from one lfd process to another; they hand
back plain arrays (``.npy``, read without pickle).
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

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
    part: tuple[int, int],
    path: str,
) -> None:
    """A child process: the preview again, rendering its share ``part`` = (k, n) of the frames into ``path`` (.npy)."""
    import lfd

    executor = lfd.create("executor", name, **{**params, "render": True})
    executor.frame_slice_ = part  # frames k, k + n, ... (the pybullet recorder reads it)
    try:
        report = executor.preview(task, list(scene), obstacles=tuple(obstacles))
    finally:
        executor.close()
    if report.frames is not None:
        np.save(path, np.asarray(report.frames, np.uint8), allow_pickle=False)


class BackgroundVideo:
    """The preview's animation rendered into ``run_dir / VIDEO_FILE`` by child processes, a share of frames each.

    With ``parts`` processes (one per core, at most 4) each simulates the whole preview and renders
    every ``parts``-th frame; :meth:`wait` puts the frames back in order and writes the GIF.
    """

    def __init__(
        self,
        run_dir: Path,
        name: str,
        params: dict[str, Any],
        task: Task,
        scene: Sequence[ObjectObservation],
        obstacles: Sequence[ObjectObservation] = (),
        frame_times: np.ndarray | None = None,
        parts: int | None = None,
    ) -> None:
        self.path = Path(run_dir) / VIDEO_FILE
        self.frame_times = frame_times
        n = parts or max(1, min(4, os.cpu_count() or 1))
        context = multiprocessing.get_context("spawn")
        self._parts = [Path(run_dir) / f".preview-part-{k}.npy" for k in range(n)]
        self._processes = [
            context.Process(
                target=_render,
                args=(name, params, task, tuple(scene), tuple(obstacles), (k, n), str(self._parts[k])),
                name=f"lfd-preview-video-{k}",
                daemon=True,
            )
            for k in range(n)
        ]
        self.started = time.perf_counter()
        for process in self._processes:
            process.start()

    def wait(self, timeout_s: float | None = None) -> Path | None:
        """Wait for the rendering; the animation's path, or None if it could not be made (or is still running)."""
        from lfd.app.figures.animation import save_animation

        end = None if timeout_s is None else time.perf_counter() + timeout_s
        for process in self._processes:
            process.join(None if end is None else max(0.0, end - time.perf_counter()))
        if any(p.is_alive() for p in self._processes):
            return None
        if self.path.is_file():
            return self.path
        try:
            if any(p.exitcode != 0 for p in self._processes) or not all(f.is_file() for f in self._parts):
                return None
            shares = [np.load(f, allow_pickle=False) for f in self._parts]
            total = sum(len(share) for share in shares)
            if total == 0:
                return None
            frames = np.empty((total, *shares[0].shape[1:]), np.uint8)
            for k, share in enumerate(shares):
                frames[k :: len(shares)] = share
            save_animation(self.path, frames, self.frame_times)
            return self.path
        finally:
            for f in self._parts:
                f.unlink(missing_ok=True)

    def stop(self) -> None:
        """End the rendering now (an interrupted run)."""
        for process in self._processes:
            if process.is_alive():
                process.terminate()
                process.join(5.0)
        for f in self._parts:
            f.unlink(missing_ok=True)
