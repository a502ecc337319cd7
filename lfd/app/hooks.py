"""How lfd calls its observer hooks: each implementation on its own, so that none breaks the run.

:func:`notify` is what :func:`lfd.app.steps.step` calls around every step; an
implementation that raises is logged as a warning on the ``lfd.observers`` logger
that names its plugin. :func:`progress_of` makes the ``progress(done, total)``
callback that long stage methods are given when they accept an optional
``progress`` argument (:func:`with_progress`); it feeds the ``lfd_progress`` hook.
"""

from __future__ import annotations

import functools
import inspect
import logging
from collections.abc import Callable
from typing import Any

__all__ = ["notify", "progress_of", "with_progress"]

_log = logging.getLogger("lfd.observers")
_warned: set[tuple[str, str]] = set()  # (plugin, hook) pairs already reported at WARNING


def notify(hook: Any, hook_name: str, **kwargs: Any) -> None:
    """Call every implementation of observer hook ``hook_name`` on its own: none may break the run.

    ``hook`` is a pluggy hook relay (``pm.hook``) or None (no observers). An implementation
    that raises is logged as a warning naming its plugin (with the traceback, once per
    plugin and hook; later failures at DEBUG), and the others are still called.
    """
    if hook is None:
        return
    caller = getattr(hook, hook_name)
    impls = caller.get_hookimpls() if hasattr(caller, "get_hookimpls") else None
    if impls is None or any(i.hookwrapper or i.wrapper for i in impls):  # not plain pluggy implementations
        _guarded(caller, "a hook wrapper" if impls else "the hook", hook_name, kwargs)
        return
    for impl in reversed(impls):  # pluggy's own order: the last registered first
        _guarded(impl.function, impl.plugin_name, hook_name, {a: kwargs.get(a) for a in impl.argnames})


def _guarded(function: Callable[..., Any], plugin: str, hook_name: str, kwargs: dict[str, Any]) -> None:
    try:
        function(**kwargs)
    except Exception as exc:  # an observer must never break the run it observes
        what = kwargs.get("step") or kwargs.get("stage") or kwargs.get("task")
        first = (plugin, hook_name) not in _warned
        _warned.add((plugin, hook_name))
        _log.log(
            logging.WARNING if first else logging.DEBUG,
            "observer %r failed in %s (%s) and is ignored: %s: %s",
            plugin,
            hook_name,
            what,
            type(exc).__name__,
            exc,
            exc_info=first,
        )


def progress_of(hook: Any, task: str) -> Callable[[int, int], None] | None:
    """A ``progress(done, total)`` callback feeding ``lfd_progress(task=task, ...)``; None without observers."""
    if hook is None:
        return None
    return lambda done, total: notify(hook, "lfd_progress", task=task, done=int(done), total=int(total))


def with_progress(method: Callable[..., Any], progress: Callable[[int, int], None] | None) -> dict[str, Any]:
    """``{"progress": progress}`` when ``method`` accepts it (an optional argument of a stage's method), else ``{}``."""
    if progress is None or not _takes_progress(getattr(method, "__func__", method)):
        return {}
    return {"progress": progress}


@functools.lru_cache(maxsize=256)
def _takes_progress(function: Callable[..., Any]) -> bool:
    try:
        return "progress" in inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False
