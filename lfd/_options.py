"""``lfd.learn``'s keyword options as the command line's overrides, composed by Hydra as ``python -m lfd`` does.

``dtw="numba"`` is the override ``dtw=numba`` (a config group's option), ``selector={"k": "all"}`` is
``selector.k=all``, ``dtw={"name": "dtaidistance", "parallel": False}`` is ``dtw=dtaidistance
dtw.parallel=false``, and ``seed=3`` is ``seed=3``. The values are written in Hydra's override grammar
(strings quoted), so that a path with spaces or the string ``"1"`` stays what it was. What Hydra refuses
is said as lfd's errors (:class:`~lfd.errors.PluginError` for a group's unknown option,
:class:`~lfd.errors.ParameterError` for an unknown key or a value of the wrong type).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from importlib import resources
from typing import Any

import numpy as np

from lfd.errors import ParameterError, PluginError

__all__ = ["overrides_of", "is_group", "render", "compose"]

_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_\-./]*\Z")
_WORDS = {"true", "false", "null", "none", "inf", "nan"}  # unquoted, Hydra reads these as other types


def is_group(key: str) -> bool:
    """Whether ``key`` is a config group of lfd's config (a folder of ``conf/``: ``dtw``, ``selector``, ...)."""
    return "." not in key and resources.files("lfd.conf").joinpath(key).is_dir() and key != "hydra"


def render(value: Any) -> str:
    """``value`` in Hydra's override grammar: ``true``, ``null``, ``0.5``, ``'a b'``, ``[1,2]``, ``{k:v}``."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):
        value = float(value)  # np.float64 is a float whose repr is np.float64(...)
        return ("inf" if value > 0 else "-inf") if math.isinf(value) else "nan" if math.isnan(value) else repr(value)
    if isinstance(value, (np.ndarray, np.generic)):
        return render(value.tolist())
    if isinstance(value, str):
        if _PLAIN.match(value) and value.lower() not in _WORDS:
            return value
        return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(render(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ",".join(f"{k}:{render(v)}" for k, v in value.items()) + "}"
    return render(str(value))


def overrides_of(options: Mapping[str, Any]) -> list[str]:
    """The command line's overrides for ``options`` (group choices first, as Hydra wants them)."""
    choices: list[str] = []
    keys: list[str] = []

    def flatten(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping) and value:
            for k, v in value.items():
                flatten(f"{prefix}.{k}", v)
        else:
            keys.append(f"{prefix}={render(value)}")

    for key, value in options.items():
        if is_group(key) and isinstance(value, str):
            choices.append(f"{key}={render(value)}")
        elif is_group(key) and isinstance(value, Mapping) and "name" in value:
            choices.append(f"{key}={render(value['name'])}")
            flatten(key, {k: v for k, v in value.items() if k != "name"})
        else:
            flatten(key, value)
    return choices + keys


def compose(overrides: list[str], owner: str) -> Any:
    """lfd's config composed from ``overrides`` with Hydra's compose API, as ``python -m lfd`` composes it.

    ``owner`` (``"lfd.learn(dtw='nope')"``) names the call in the errors.
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from lfd.app.config import register_configs

    register_configs()  # the options of plugins that ship no YAML, as the CLI registers them
    try:
        if GlobalHydra.instance().is_initialized():  # e.g. a test that initialised Hydra for its process
            return hydra_compose(config_name="config", overrides=overrides)
        with initialize_config_module(config_module="lfd.conf", version_base="1.3"):
            return hydra_compose(config_name="config", overrides=overrides)
    except Exception as exc:
        raise _said(exc, owner) from None


def _said(exc: Exception, owner: str) -> Exception:
    """What Hydra raised while composing, as lfd's error naming the option and how to fix it."""
    from hydra.errors import HydraException, MissingConfigException

    if isinstance(exc, MissingConfigException) and "Could not find" in str(exc):
        found = re.search(r"Could not find '([^/']+)/([^']*)'", str(exc))
        group, name = found.groups() if found else ("the group", "?")
        options = sorted(exc.options or [])
        return PluginError(
            f"{owner}: {group}={name!r} is not an option of lfd's config: expected one of {options}, received "
            f"{name!r}. Choose one of them, or install the plugin that adds it."
        )
    if isinstance(exc, HydraException):
        key = re.search(r"override '([^']+)'", str(exc))
        cause = str(exc.__cause__).split("\n")[0] if exc.__cause__ is not None else str(exc).split("\n")[0]
        if key and "not in" in cause:
            return ParameterError(
                f"{owner}: lfd's config has no key {key.group(1)!r} ({cause}): expected a key of the config or "
                "of a group's option, received an unknown one. Check its spelling; python -m lfd --help lists "
                "the groups, their options and their keys."
            )
        return ParameterError(
            f"{owner}: the options cannot be composed into lfd's config: {cause}. Expected values of the "
            "types the config declares (python -m lfd --help lists them)."
        )
    return exc
