"""How a run stops when it is asked to: Ctrl-C (SIGINT) and SIGTERM end it the same way.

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

__all__ = ["EXIT_INTERRUPTED", "EXIT_TERMINATED", "Terminated", "sigterm_as_interrupt", "stop_reason"]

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
