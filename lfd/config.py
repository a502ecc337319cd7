"""The typed schema of lfd's top-level config and the config options of plugins.

The slot groups (``source``, ``dtw``, ...) are YAML files in ``conf/<slot>/``;
each holds ``name`` (the registered implementation) and that implementation's
constructor arguments, which :func:`lfd.plugins.create` checks. The top-level
keys are typed here, so that ``seed=abc`` or ``stage=nope`` is refused by Hydra
before anything runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from importlib import resources
from typing import Any, Optional

from lfd.stages import SLOTS


class StageName(str, Enum):
    """Which part of the flow a run performs."""

    acquire = "acquire"
    learn = "learn"
    online = "online"
    all = "all"
    library = "library"


class LibraryAction(str, Enum):
    list = "list"
    show = "show"
    delete = "delete"


@dataclass
class PathsConfig:
    root: str = "${oc.env:LFD_HOME,outputs/store}"
    recordings: str = "${paths.root}/recordings"
    library: str = "${paths.root}/library.sqlite"


@dataclass
class LibraryConfig:
    action: LibraryAction = LibraryAction.list
    task: Optional[str] = None
    version: Optional[int] = None


@dataclass
class LfdConfig:
    """Top-level keys. The slot groups are free-form here and checked by ``lfd.create``."""

    stage: StageName = StageName.all
    seed: int = 0
    task: str = "assembly"
    figures: bool = True
    n_points: int = 400
    paths: PathsConfig = field(default_factory=PathsConfig)
    library: LibraryConfig = field(default_factory=LibraryConfig)
    source: Any = None
    dtw: Any = None
    compute: Any = None
    selector: Any = None
    gmm: Any = None
    segmenter: Any = None
    scene: Any = None
    executor: Any = None


def shipped_options(slot: str) -> set[str]:
    """Names of the YAML files lfd ships for ``slot`` (inside the installed package)."""
    folder = resources.files("lfd.conf").joinpath(slot)
    if not folder.is_dir():
        return set()
    return {p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")}


def register_configs() -> None:
    """Store the schema, and a config option for every plugin implementation without a YAML.

    A third-party package thus adds ``dtw=<its name>`` by its entry point alone:
    the option's keys are its constructor's keyword defaults.
    """
    from hydra.core.config_store import ConfigStore

    from lfd.plugins import get_registry

    store = ConfigStore.instance()
    store.store(name="lfd_schema", node=LfdConfig)
    registry = get_registry()
    for slot in SLOTS:
        shipped = shipped_options(slot)
        for name in registry.names(slot):
            if name in shipped:
                continue
            impl = registry.get(slot, name)
            node = {"name": name, **{k: v for k, v in impl.cls.default_params().items() if _plain_default(v)}}
            store.store(group=slot, name=name, node=node, provider=impl.plugin)


def _plain_default(value: Any) -> bool:
    return value is None or isinstance(value, (bool, int, float, str, list, dict))


def stage_params(node: Any) -> tuple[str, dict[str, Any]]:
    """Split a slot's config node into ``(name, constructor keyword arguments)``."""
    from omegaconf import OmegaConf

    params = OmegaConf.to_container(node, resolve=True) if not isinstance(node, dict) else dict(node)
    name = params.pop("name")
    return name, params
