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
    """No task in the library matches the perceived scene."""
