"""Progress bars for long steps, as an ``lfd_progress`` observer, drawn by tqdm.

tqdm (rather than rich): one small pure-Python dependency that imports in about 40 ms
(and only here, once a bar is due), with the rate and the time left built in, a
``delay`` so that only work lasting more than about a second gets a bar, and
``tqdm.external_write_mode`` so that log lines (lfd's console handler) print
cleanly above the bars. Nothing is drawn, and tqdm is not imported, when the stream
is not a terminal: CI logs and pipes stay clean.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from lfd import hookimpl

#: the unit of a task's steps, by the task's first word (``dtw left`` -> blocks of the distance matrices)
UNITS = {"dtw": "block", "EM": "it", "acquire": "teacher", "preview": "tick", "execute": "tick"}


class ProgressBar:
    """One tqdm bar per task (``dtw left``, ``EM right``, ``acquire``, ``preview``, ...) on a terminal.

    Register it with the plugin manager (``pm.register(ProgressBar())``); the
    pipeline turns the ``progress(done, total)`` calls of long stage methods into
    ``lfd_progress`` hooks. In logs, CI and pipes it stays silent.

    Parameters
    ----------
    stream : text stream, optional
        Where to draw; default ``sys.stderr`` at the time of each call.
    delay : float
        Seconds a task must run before its bar appears (tqdm's ``delay``).
    """

    def __init__(self, stream: TextIO | None = None, delay: float = 1.0) -> None:
        self.stream = stream
        self.delay = delay
        self._bars: dict[str, Any] = {}  # task -> its open tqdm bar

    @hookimpl
    def lfd_progress(self, task: str, done: int, total: int) -> None:
        stream = self.stream if self.stream is not None else sys.stderr
        isatty = getattr(stream, "isatty", None)
        if total <= 0 or isatty is None or not isatty():
            return
        bar = self._bars.get(task)
        if bar is None or bar.total != total or done < bar.n:  # a new run of the same task
            if bar is not None:
                bar.close()
            from tqdm import tqdm

            unit = UNITS.get(task.split(" ", 1)[0], "it")
            bar = self._bars[task] = tqdm(
                total=total, desc=task, unit=unit, file=stream, delay=self.delay, dynamic_ncols=True, leave=True
            )
        bar.update(min(done, total) - bar.n)
        if done >= total:
            bar.close()
            del self._bars[task]

    def close(self) -> None:
        """Close every open bar (a task that ended early, by an error)."""
        for bar in self._bars.values():
            bar.close()
        self._bars.clear()
