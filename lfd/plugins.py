"""The plugin manager and the registry of stage implementations.

Plugins arrive only through the ``lfd`` entry-point group, built-ins included:

.. code-block:: toml

    [project.entry-points.lfd]
    mine = "lfd_mine"          # a module with @lfd.hookimpl def lfd_register(registry)

Nothing is loaded by ``import lfd``; the first :func:`get_plugin_manager` call
loads the entry points, lfd's own first. A plugin that fails to import (any
exception, ``SystemExit`` included), whose hooks do not match the specifications,
or whose ``lfd_register`` fails (a name another plugin took, an unknown slot, a
class that is not a stage) is reported by name with a ``RuntimeWarning`` and
skipped whole, so one broken third-party package takes down neither the
built-ins nor ``--help``; :class:`Registry` lists it in the unknown-name error.

A stage object that raises anything but an :class:`~lfd.errors.LfdError` in its
constructor or its work is named by :func:`stage_error`: a
:class:`~lfd.errors.StageError` such as "dtw=mine (MyDTW) failed in pairwise_block: ...".
"""

from __future__ import annotations

import contextlib
import difflib
import functools
import importlib.metadata
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import pluggy

from lfd import hookspecs
from lfd.errors import LfdError, ParameterError, PluginError, StageError
from lfd.stages import CONTRACTS, SLOTS, Stage

__all__ = [
    "ENTRY_POINT_GROUP",
    "Implementation",
    "Registry",
    "get_plugin_manager",
    "get_registry",
    "available",
    "create",
    "stage_error",
]

ENTRY_POINT_GROUP = "lfd"


@dataclass(frozen=True)
class Implementation:
    """One registered implementation of a slot."""

    slot: str
    name: str
    cls: type[Stage]
    plugin: str


class Registry:
    """Maps ``(slot, name)`` to a stage class. Filled by the ``lfd_register`` hook."""

    def __init__(self) -> None:
        self._impls: dict[tuple[str, str], Implementation] = {}
        self.broken: dict[str, str] = {}
        self._current_plugin = "?"

    def add(self, slot: str, name: str, cls: type[Stage]) -> None:
        """Register ``cls`` as implementation ``name`` of ``slot``."""
        if slot not in CONTRACTS:
            raise PluginError(
                f"Plugin {self._current_plugin!r} registers {name!r} for an unknown slot {slot!r}: "
                f"expected one of {list(SLOTS)}. Fix the registry.add() call in that plugin."
            )
        if not (isinstance(cls, type) and issubclass(cls, CONTRACTS[slot])):
            raise PluginError(
                f"Plugin {self._current_plugin!r} registers {name!r} for slot {slot!r} with {cls!r}: "
                f"expected a subclass of lfd.stages.{CONTRACTS[slot].__name__}. Derive the class from it."
            )
        key = (slot, name)
        if key in self._impls and self._impls[key].cls is not cls:
            raise PluginError(
                f"Two plugins register {slot}={name}: {self._impls[key].plugin!r} and "
                f"{self._current_plugin!r}. Rename one of them."
            )
        self._impls[key] = Implementation(slot, name, cls, self._current_plugin)

    def remove_plugin(self, plugin: str) -> None:
        """Forget every implementation ``plugin`` registered (it is skipped as broken)."""
        self._impls = {key: impl for key, impl in self._impls.items() if impl.plugin != plugin}

    def of_class(self, cls: type) -> Implementation | None:
        """The registered implementation whose class is ``cls``, if any."""
        return next((impl for impl in self._impls.values() if impl.cls is cls), None)

    def names(self, slot: str) -> list[str]:
        _check_slot(slot)
        return sorted(name for (s, name) in self._impls if s == slot)

    def implementations(self) -> list[Implementation]:
        return sorted(self._impls.values(), key=lambda i: (i.slot, i.name))

    def get(self, slot: str, name: str) -> Implementation:
        _check_slot(slot)
        key = (slot, name)
        if key not in self._impls:
            names = self.names(slot)
            close = difflib.get_close_matches(str(name), names, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            broken = "".join(f" Plugin {p!r} failed to load: {why}." for p, why in self.broken.items())
            raise PluginError(
                f"Unknown {slot} implementation {name!r}: expected one of {names}, received {name!r}.{hint} "
                f"Choose one of those ({slot}=<name>), or install the plugin package that provides it.{broken}"
            )
        return self._impls[key]


def _check_slot(slot: str) -> None:
    if slot not in CONTRACTS:
        raise PluginError(f"Unknown slot {slot!r}: expected one of {list(SLOTS)}, received {slot!r}.")


def _skip(pm: pluggy.PluginManager, registry: Registry, name: str, what: str, exc: BaseException) -> None:
    """Report plugin ``name`` as broken and take it out of the manager and the registry."""
    reason = f"{type(exc).__name__}: {exc}"
    registry.broken[name] = reason
    registry.remove_plugin(name)
    with contextlib.suppress(Exception):
        if pm.has_plugin(name):
            pm.unregister(name=name)
    warnings.warn(f"lfd plugin {name!r} {what} and is skipped: {reason}", RuntimeWarning, stacklevel=3)


def _entry_points() -> list[Any]:
    """The ``lfd`` entry points, lfd's own first: a plugin taking a built-in's name is the one skipped."""
    eps = importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)

    def builtin(ep: Any) -> bool:
        try:
            return (ep.dist.metadata["Name"] or "").lower() == "lfd"
        except Exception:  # no distribution (or a broken one): a third party's
            return False

    return sorted(eps, key=lambda e: (not builtin(e), e.name))


def _load_entry_points(pm: pluggy.PluginManager, registry: Registry) -> None:
    for ep in _entry_points():
        if pm.has_plugin(ep.name):
            continue
        try:
            module = ep.load()
            pm.register(module, name=ep.name)
            pm.check_pending()  # a hook name without a specification (a typo) is this plugin's
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # SystemExit too: a plugin's import must not end or replace lfd
            _skip(pm, registry, ep.name, f"({ep.value}) failed to load", exc)


@functools.lru_cache(maxsize=1)
def get_plugin_manager() -> pluggy.PluginManager:
    """Build the plugin manager once: hookspecs, entry points, then registration."""
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    registry = Registry()
    _load_entry_points(pm, registry)
    for plugin_name, plugin in list(pm.list_name_plugin()):
        register = getattr(plugin, "lfd_register", None)
        if register is None:
            continue
        registry._current_plugin = plugin_name
        try:
            register(registry=registry)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # a taken name, an unknown slot, not a stage class, or its own bug
            _skip(pm, registry, plugin_name, "failed to register", exc)
    registry._current_plugin = "?"
    pm.lfd_registry = registry  # type: ignore[attr-defined]
    return pm


def get_registry() -> Registry:
    """The registry of the (cached) plugin manager."""
    return get_plugin_manager().lfd_registry  # type: ignore[attr-defined]


def available(slot: str) -> list[str]:
    """Names of the implementations of ``slot``, e.g. ``available("dtw")``."""
    return get_registry().names(slot)


def create(slot: str, name: str, **params: Any) -> Stage:
    """Build a configured stage object, e.g. ``create("dtw", "numba", cost="absolute")``.

    Unknown parameter names and values of the wrong type or range raise
    :class:`lfd.errors.ParameterError`.
    """
    impl = get_registry().get(slot, name)
    allowed = impl.cls.param_names()
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise ParameterError(
            f"Unknown parameter(s) {unknown} for {slot}={name} ({impl.cls.__name__}): expected some of "
            f"{allowed}. Fix the key in conf/{slot}/{name}.yaml or on the command line ({slot}.<key>=...)."
        )
    params = {k: _plain(v) for k, v in params.items()}
    try:
        stage = impl.cls(**params)
    except TypeError as exc:
        raise ParameterError(f"Cannot build {slot}={name} ({impl.cls.__name__}) from {params}: {exc}.") from exc
    except LfdError:
        raise
    except Exception as exc:
        raise _failure(impl, "__init__", exc, None) from exc
    try:
        stage.validate_params()
    except LfdError:
        raise
    except Exception as exc:
        raise _failure(impl, "validate_params", exc, None) from exc
    return stage


def stage_error(exc: Exception, stages: Sequence[Stage], method: str, step: str | None = None) -> StageError:
    """A :class:`StageError` that names which of ``stages`` raised ``exc``, and in which method.

    The culprit is the stage whose method is the innermost one in ``exc``'s traceback; without
    one, ``stages[0]`` and ``method`` (what the step called). Only for errors that are not
    :class:`LfdError` (those pass through unchanged).
    """
    culprit, where = stages[0], method
    tb = exc.__traceback__
    frames = []
    while tb is not None:
        frames.append(tb.tb_frame)
        tb = tb.tb_next
    owned = [(s, f.f_code.co_name) for f in reversed(frames) for s in stages if f.f_locals.get("self") is s]
    if owned:  # the innermost stage, named by its innermost public method (pairwise_block, not a _helper)
        culprit = owned[0][0]
        names = [name for s, name in owned if s is culprit]
        where = next((name for name in names if not name.startswith("_")), names[0])
    cls = type(culprit)
    impl = get_registry().of_class(cls) or Implementation(cls.slot or "stage", "?", cls, "?")
    return _failure(impl, where, exc, step)


def _failure(impl: Implementation, method: str, exc: BaseException, step: str | None) -> StageError:
    during = f" during step {step!r}" if step else ""
    plugin = f", plugin {impl.plugin!r}" if impl.plugin != "?" else ""
    others = [n for n in get_registry().names(impl.slot) if n != impl.name] if impl.slot in CONTRACTS else []
    cls = impl.cls.__name__
    label = f"{impl.slot}={impl.name} ({cls}{plugin})" if impl.name != "?" else f"the {impl.slot} stage {cls}"
    return StageError(
        f"{label} failed in {method}{during}: "
        f"{type(exc).__name__}: {exc}. Expected a result or an lfd error, received this exception from the stage's "
        f"code (its traceback is in the run's log file). Report it to the plugin's authors, or choose another "
        f"{impl.slot}" + (f" (one of {others})." if others else "."),
        slot=impl.slot,
        name=impl.name,
        cls=impl.cls.__name__,
        method=method,
        cause=exc,
        step=step,
    )


def _plain(value: Any) -> Any:
    """OmegaConf containers to plain lists and dicts, so that stages see ordinary Python."""
    if type(value).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(value, resolve=True)
    return value
