"""The exceptions lfd raises at its users.

Every message says what happened, what was expected, what was received and how
to fix it. They subclass the built-in exception a Python user would catch
anyway (``ValueError``, ``LookupError``, ``RuntimeError``).
"""

from __future__ import annotations

__all__ = [
    "LfdError",
    "DataError",
    "ParameterError",
    "PluginError",
    "NotFittedError",
    "StageUnavailableError",
    "LibraryError",
    "NoMatchError",
    "StageError",
]


class LfdError(Exception):
    """Base class of every error lfd raises on purpose."""


class DataError(LfdError, ValueError):
    """A recording, scene or file does not hold what lfd needs."""


class ParameterError(LfdError, ValueError):
    """A stage was given a hyper-parameter of the wrong type or range."""


class PluginError(LfdError, LookupError):
    """An unknown plugin name, or a plugin that failed to load."""


class NotFittedError(LfdError, RuntimeError):
    """A stage object was used before ``fit``."""


class StageUnavailableError(LfdError, RuntimeError):
    """A part of the flow that this configuration cannot run."""


class LibraryError(LfdError, RuntimeError):
    """The task library file cannot be used as asked."""


class NoMatchError(LfdError, LookupError):
    """No task in the library matches the perceived scene.

    ``why`` says what was compared and, for a refusal, why (``online.match_why``); the message by default.
    """

    def __init__(self, message: str, why: str | None = None) -> None:
        super().__init__(message)
        self.why = message if why is None else why


class StageError(LfdError, RuntimeError):
    """A stage implementation (built-in or a plugin's) raised something other than an :class:`LfdError`.

    The message names the slot, the implementation and the method that failed;
    the original exception is ``__cause__`` (and :attr:`cause`), its traceback
    goes to the log file.

    Attributes
    ----------
    slot, name : str
        ``dtw`` and ``mine`` for ``dtw=mine``.
    cls : str
        The implementing class's name.
    method : str
        ``__init__``, ``pairwise_block``, ``fit``, ...
    step : str or None
        The step of the run it failed in (a key of :data:`lfd.steps.STEPS`), if any.
    cause : BaseException
    """

    def __init__(
        self,
        message: str,
        *,
        slot: str,
        name: str,
        cls: str,
        method: str,
        cause: BaseException,
        step: str | None = None,
    ) -> None:
        super().__init__(message)
        self.slot, self.name, self.cls, self.method, self.step, self.cause = slot, name, cls, method, step, cause
