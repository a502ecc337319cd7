"""A run's logging: lfd's loggers (``lfd`` and its children), the console, ``lfd.log``, the run log.

``python -m lfd`` configures Python logging through Hydra's ``hydra/job_logging``;
lfd's own choice is ``conf/hydra/job_logging/lfd.yaml``:

- ``lfd.log`` in the run directory: lfd's records from DEBUG (every step, its time,
  each repair, tracebacks of unexpected errors) and other libraries' from INFO;
- the console (standard error, :class:`ConsoleHandler`): lfd's records from INFO and
  other libraries' from WARNING (:class:`ConsoleFilter`), so that no third-party INFO
  line reaches it; ``quiet=true`` (``-q``) keeps warnings and errors only;
  ``hydra.verbose=true`` (or ``hydra.verbose=lfd``) shows DEBUG as well.

``hydra/job_logging=default`` (Hydra's own) or ``none`` are honoured as Hydra
documents them. The final report and the prompts are not log records: they go to
standard output. During a run, :func:`run_logging` also forwards lfd's INFO and
above into the MCAP run log (``/lfd/log``) and collects its warnings for ``summary.json``.
"""

from __future__ import annotations

import logging
import re
import sys
import warnings as _warnings  # run_logging's parameter is called warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from lfd.hookspecs import hookimpl

__all__ = [
    "ConsoleFilter",
    "ConsoleFormatter",
    "ConsoleHandler",
    "configure_console",
    "run_logging",
    "deprecations_logged",
    "is_lfd",
    "StepLog",
]

_LEVEL_WORDS = {logging.WARNING: "warning", logging.ERROR: "error", logging.CRITICAL: "error"}
_LFD_DEPRECATION = r".*deprecated since lfd "  # the words of every deprecation lfd says (CHANGELOG.md's policy)


def is_lfd(name: str) -> bool:
    """Whether logger ``name`` is lfd's (``lfd`` or a child such as ``lfd.repairs``)."""
    return name == "lfd" or name.startswith("lfd.")


class ConsoleFilter(logging.Filter):
    """What reaches the console: lfd's records from INFO, others' from WARNING (see the module docstring).

    Parameters
    ----------
    quiet : bool
        Only warnings and errors (lfd's), errors (others').
    verbose : bool or str or list of str
        Hydra's ``hydra.verbose``: True shows every record the loggers let through,
        ``"lfd"`` (or a list naming it) lfd's DEBUG records.
    """

    def __init__(self, quiet: bool = False, verbose: Any = False) -> None:
        super().__init__()
        self.quiet = bool(quiet)
        self.verbose = verbose

    def filter(self, record: logging.LogRecord) -> bool:
        if self.verbose is True:
            return True
        if is_lfd(record.name):
            names = [self.verbose] if isinstance(self.verbose, str) else list(self.verbose or [])
            floor = logging.DEBUG if any(is_lfd(str(n)) for n in names) else logging.INFO
            return record.levelno >= (logging.WARNING if self.quiet else floor)
        return record.levelno >= (logging.ERROR if self.quiet else logging.WARNING)


class ConsoleFormatter(logging.Formatter):
    """``lfd: <message>``, ``lfd: warning: <message>``; ``<logger>: WARNING: <message>`` for other libraries.

    No tracebacks on the console: they go to ``lfd.log``.
    """

    def format(self, record: logging.LogRecord) -> str:
        word = _LEVEL_WORDS.get(record.levelno)
        if is_lfd(record.name):
            return f"lfd: {word}: {record.getMessage()}" if word else f"lfd: {record.getMessage()}"
        return f"{record.name}: {record.levelname}: {record.getMessage()}"


class ConsoleHandler(logging.StreamHandler):
    """A stream handler on the current ``sys.stderr`` that writes around tqdm's progress bars."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property
    def stream(self) -> TextIO:
        return sys.stderr  # the current one: pytest and contextlib swap it

    @stream.setter
    def stream(self, value: TextIO) -> None:
        pass

    def emit(self, record: logging.LogRecord) -> None:
        tqdm = sys.modules.get("tqdm")
        if tqdm is None:
            super().emit(record)
            return
        with tqdm.tqdm.external_write_mode(file=self.stream):  # clears and redraws the bars around the line
            super().emit(record)


def configure_console(quiet: bool = False, verbose: Any = False) -> bool:
    """Set ``quiet`` and ``verbose`` on lfd's console filters (none when another job_logging is chosen)."""
    found = False
    for handler in logging.getLogger().handlers:
        for f in handler.filters:
            if isinstance(f, ConsoleFilter):
                f.quiet, f.verbose, found = bool(quiet), verbose, True
    return found


class _RunHandler(logging.Handler):
    """Forwards lfd's records of a run to its MCAP run log, and keeps its warnings for ``summary.json``."""

    def __init__(self, run_log: Any, warnings: list[str]) -> None:
        super().__init__(logging.INFO)
        self.run_log, self.warnings = run_log, warnings

    def emit(self, record: logging.LogRecord) -> None:
        try:
            message = record.getMessage()
            if record.levelno >= logging.WARNING:
                self.warnings.append(message)
            if self.run_log is not None and not self.run_log.closed:
                self.run_log.log_record(record.name, record.levelname.lower(), message)
        except Exception:  # a broken run log: stop forwarding (lfd.log and the summary still get the records)
            self.run_log = None


@contextmanager
def run_logging(run_log: Any, warnings: list[str]) -> Iterator[Any]:
    """During the block: lfd's INFO and above go to ``run_log`` too, and its warnings into ``warnings``.

    Yields the handler: set its ``run_log`` when the run log is opened later.

    When nothing has set a level on the ``lfd`` logger (a run inside a Python
    process that configured no logging), INFO is let through for the block, so
    that the run log and the summary see the repairs; the console stays as the
    process configured it (Python's default shows warnings only).
    """
    logger = logging.getLogger("lfd")
    handler = _RunHandler(run_log, warnings)
    level = logger.level
    if level == logging.NOTSET:
        logger.setLevel(logging.INFO)
    logger.addHandler(handler)
    try:
        with deprecations_logged():
            yield handler
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


@contextmanager
def deprecations_logged() -> Iterator[None]:
    """During the block, lfd's own ``DeprecationWarning`` (:func:`lfd._version.deprecated`, the renamed hooks) is a
    WARNING of ``lfd.deprecation``, once per place: Python hides a DeprecationWarning outside ``__main__``, so a
    command line's user would never see it; as a record, the console, ``lfd.log`` and ``summary.json`` say it."""
    with _warnings.catch_warnings():  # restores the filters and showwarning afterwards
        _warnings.filterwarnings("default", category=DeprecationWarning, message=_LFD_DEPRECATION)
        shown = _warnings.showwarning

        def show(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
            if issubclass(category, DeprecationWarning) and re.match(_LFD_DEPRECATION, str(message)):
                logging.getLogger("lfd.deprecation").warning("%s", message)
            else:
                shown(message, category, *args, **kwargs)

        _warnings.showwarning = show
        yield


class StepLog:
    """An observer that logs each step's start, end (with its time) and failure at DEBUG on ``lfd.steps``.

    Into ``lfd.log``; the console shows them with ``hydra.verbose=lfd``.
    """

    def __init__(self) -> None:
        import time

        self._clock = time.perf_counter
        self._log = logging.getLogger("lfd.steps")
        self._started: dict[tuple[str, Any], float] = {}

    @staticmethod
    def _label(step: str, inputs: dict[str, Any]) -> str:
        return f"{step} (arm={inputs['arm']})" if "arm" in inputs else step

    @hookimpl
    def lfd_step_start(self, step: str, inputs: dict[str, Any]) -> None:
        self._started[(step, inputs.get("arm"))] = self._clock()
        self._log.debug("%s started", self._label(step, inputs))

    @hookimpl
    def lfd_step_end(self, step: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        seconds = self._clock() - self._started.pop((step, inputs.get("arm")), self._clock())
        self._log.debug("%s finished in %.3f s", self._label(step, inputs), seconds)

    @hookimpl
    def lfd_step_error(self, step: str, inputs: dict[str, Any], error: BaseException) -> None:
        self._started.pop((step, inputs.get("arm")), None)
        self._log.debug("%s failed: %s: %s", self._label(step, inputs), type(error).__name__, error)
