"""The plugin manager and the registry of stage implementations.

Plugins arrive only through the ``lfd`` entry-point group, built-ins included:

.. code-block:: toml

    [project.entry-points.lfd]
    mine = "lfd_mine"          # a module with @lfd.hookimpl def lfd_register(registry)

Nothing is loaded by ``import lfd``; the first :func:`get_plugin_manager` call
loads the entry points. A plugin that fails to import is reported by name and
skipped, so one broken third-party package does not take the built-ins down.
"""

from __future__ import annotations

import difflib
import functools
import importlib.metadata
import warnings
from dataclasses import dataclass
from typing import Any

import pluggy

from lfd import hookspecs
from lfd.errors import ParameterError, PluginError
from lfd.stages import CONTRACTS, SLOTS, Stage

__all__ = [
    "ENTRY_POINT_GROUP",
    "Implementation",
    "Registry",
    "get_plugin_manager",
    "get_registry",
    "available",
    "create",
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


def _load_entry_points(pm: pluggy.PluginManager, registry: Registry) -> None:
    for ep in sorted(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        if pm.has_plugin(ep.name):
            continue
        try:
            module = ep.load()
            pm.register(module, name=ep.name)
        except Exception as exc:  # a broken third-party plugin must not take the others down
            registry.broken[ep.name] = f"{type(exc).__name__}: {exc}"
            warnings.warn(
                f"lfd plugin {ep.name!r} ({ep.value}) failed to load and is skipped: {exc}",
                RuntimeWarning,
                stacklevel=2,
            )


@functools.lru_cache(maxsize=1)
def get_plugin_manager() -> pluggy.PluginManager:
    """Build the plugin manager once: hookspecs, entry points, then registration."""
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    registry = Registry()
    _load_entry_points(pm, registry)
    pm.check_pending()
    for plugin_name, plugin in pm.list_name_plugin():
        if not hasattr(plugin, "lfd_register"):
            continue
        registry._current_plugin = plugin_name
        try:
            plugin.lfd_register(registry=registry)
        except PluginError:
            raise
        except Exception as exc:
            registry.broken[plugin_name] = f"{type(exc).__name__}: {exc}"
            warnings.warn(
                f"lfd plugin {plugin_name!r} failed to register and is skipped: {exc}", RuntimeWarning, stacklevel=2
            )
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
    stage.validate_params()
    return stage


def _plain(value: Any) -> Any:
    """OmegaConf containers to plain lists and dicts, so that stages see ordinary Python."""
    if type(value).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(value, resolve=True)
    return value
