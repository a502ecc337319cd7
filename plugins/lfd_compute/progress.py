"""A terminal progress bar for long computations, as an ``lfd_progress`` observer."""

from __future__ import annotations

import sys
from typing import TextIO

from lfd import hookimpl


class ProgressBar:
    """Draws ``task [#####.....] done/total`` on stderr, only when stderr is a terminal.

    Register it with the plugin manager (``pm.register(ProgressBar())``); the
    pipeline turns ``compute.pairwise``'s ``progress(done, total)`` calls into
    ``lfd_progress`` hooks. In logs, CI and pipes it stays silent.

    Parameters
    ----------
    stream : text stream, optional
        Where to draw; default ``sys.stderr`` at the time of each call.
    width : int
        Characters of the bar itself.
    """

    def __init__(self, stream: TextIO | None = None, width: int = 30) -> None:
        self.stream = stream
        self.width = width
        self._shown: dict[str, int] = {}  # task -> last drawn percentage, to avoid flooding

    @hookimpl
    def lfd_progress(self, task: str, done: int, total: int) -> None:
        stream = self.stream if self.stream is not None else sys.stderr
        isatty = getattr(stream, "isatty", None)
        if total <= 0 or isatty is None or not isatty():
            return
        percent = int(100 * done / total)
        if self._shown.get(task) == percent and done < total:
            return
        self._shown[task] = percent
        filled = int(self.width * done / total)
        bar = "#" * filled + "." * (self.width - filled)
        end = "\n" if done >= total else ""
        stream.write(f"\r{task} [{bar}] {done}/{total} {percent:3d}%{end}")
        stream.flush()
        if done >= total:
            self._shown.pop(task, None)
