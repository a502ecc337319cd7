"""How a run ends: its exit statuses; and how it stops when asked to: Ctrl-C (SIGINT) and SIGTERM alike.

SIGTERM is what ``timeout``, systemd and ``docker stop`` send. While a run lasts,
:func:`sigterm_as_interrupt` turns it into :class:`Terminated`, a ``KeyboardInterrupt``, so that
every place that already stops cleanly on Ctrl-C (the background video, the console, the run
log, ``summary.json``) does the same for it. The CLI then says one line and exits with 130 or 143.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = [
    "EXIT_INTERNAL",
    "EXIT_ERROR",
    "EXIT_NO_MATCH",
    "EXIT_NOT_DONE",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "Terminated",
    "sigterm_as_interrupt",
    "stop_reason",
]

EXIT_INTERNAL = 1  # an internal error: its traceback is in lfd.log
EXIT_ERROR = 2  # an error meant for users, printed without a traceback
EXIT_NO_MATCH = 3  # no task of the library matches the scene
EXIT_NOT_DONE = 4  # the task was not done: the execution failed, or a predicted failure was not executed

EXIT_INTERRUPTED = 130  # Ctrl-C (SIGINT)
EXIT_TERMINATED = 143  # SIGTERM: 128 + 15, as a shell reports a process that SIGTERM ended


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread as Ctrl-C is: the run stops the same way (summary, run log closed)."""


def stop_reason(exc: KeyboardInterrupt) -> tuple[str, int]:
    """How a stop is said, and its exit status.

    ``("terminated (SIGTERM)", 143)`` for :class:`Terminated`, else ``("interrupted (Ctrl-C)", 130)``.
    """
    if isinstance(exc, Terminated):
        return "terminated (SIGTERM)", EXIT_TERMINATED
    return "interrupted (Ctrl-C)", EXIT_INTERRUPTED


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While the ``with`` block lasts, SIGTERM raises :class:`Terminated` in the main thread (once; later ones wait)."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers live in the main thread only (a sweep's job in a worker thread)
        return

    def terminate(signum: int, frame: Any) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # the run is stopping: let it write its summary
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
