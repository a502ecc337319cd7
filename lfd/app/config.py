"""The typed schema of lfd's top-level config and the config options of plugins.

The slot groups (``source``, ``dtw``, ...) are YAML files in ``conf/<slot>/``;
each holds ``name`` (the registered implementation) and that implementation's
constructor arguments, which :func:`lfd.plugins.create` checks. The top-level
keys are typed here, so that ``seed=abc`` or ``stage=nope`` is refused by Hydra
before anything runs.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass, field, make_dataclass
from enum import Enum
from functools import partial
from importlib import resources
from typing import Any

from lfd.app.console.confirm import ConfirmConfig
from lfd.errors import PluginError
from lfd.stages import SLOTS, Stage


class StageName(str, Enum):
    """Which part of the flow a run performs."""

    acquire = "acquire"
    learn = "learn"
    online = "online"
    all = "all"
    library = "library"
    correct = "correct"
    export = "export"


class LibraryAction(str, Enum):
    """``stage=library library.action=...``; ``activate`` makes ``library.version`` the one matching uses."""

    list = "list"
    show = "show"
    delete = "delete"
    activate = "activate"


@dataclass
class PathsConfig:
    root: str = "${oc.env:LFD_HOME,outputs/store}"
    recordings: str = "${paths.root}/recordings"
    library: str = "${paths.root}/library.sqlite"


@dataclass
class LibraryConfig:
    action: LibraryAction = LibraryAction.list
    task: str | None = None
    version: int | None = None


@dataclass
class CorrectConfig:
    """``stage=correct``: the action to show again (:mod:`lfd.app.commands.correct`)."""

    arm: str | None = None
    action: str | None = None  # a kind (approach, grasp, carry, release, retreat) or an index of the task's actions
    version: int | None = None  # None: the version stage=online uses
    path: str | None = None  # None: the live source (source=sim) records the correction
    blend_s: float = 0.5


class ExportFormat(str, Enum):
    """``stage=export export.format=...`` (:mod:`lfd.app.commands.export`)."""

    csv = "csv"
    ros2 = "ros2"
    urscript = "urscript"
    lerobot = "lerobot"


@dataclass
class URScriptConfig:
    motion: str = "movel"  # movel (Cartesian waypoints) | servoj (the joint trajectory)
    gripper_output: int = 0  # the standard digital output that switches the gripper
    speed: float = 0.25  # m/s (movel)
    acceleration: float = 0.5  # m/s^2 (movel)
    blend_m: float = 0.005  # movel blend radius
    step_m: float = 0.01  # a movel waypoint every this much travel
    dwell_s: float = 0.4  # wait at each gripper switch (movel)
    lookahead_s: float = 0.1  # servoj's lookahead_time (0.03 to 0.2 s)
    gain: int = 300  # servoj's gain (100 to 2000)


@dataclass
class ExportConfig:
    """``stage=export``: the format, where to, and each format's options."""

    format: ExportFormat = ExportFormat.csv
    path: str | None = None  # None: <run directory>/export
    overwrite: bool = False  # replace an earlier export there (else refused); lfd.io.export_target
    frame: str = "world"  # the frame_id of the exported poses (ros2)
    rate_hz: float = 25.0  # points per second of the exported joint trajectory (ros2)
    start: Any = None  # per arm the joint configuration (rad) the robot programs start from; None: the cell's home
    controller: str = "cb3"  # the UR controller servoj streams to: cb3 (125 Hz) | e-series (500 Hz)
    speed_scale: float = 0.5  # the share of the joint velocity and acceleration limits the programs plan at
    retime: bool = True  # slow the previewed plan to those limits (false: the preview's timing, refused if too fast)
    fps: float | None = None  # frames per second of a LeRobot dataset; None: the recordings' rate
    urscript: URScriptConfig = field(default_factory=URScriptConfig)


@dataclass
class LfdConfig:
    """Top-level keys. The slot groups are free-form here and checked by ``lfd.create``."""

    stage: StageName = StageName.all
    seed: int = 0
    task: str | None = None  # None: derived from the source (sim -> assembly, files -> the file's stem, ...)
    figures: Any = True  # true | false | {enabled, format: png|svg|pdf} (lfd.app.figures.learning.figure_settings)
    n_points: int = 400  # checked against N_POINTS at start-up (config_checks)
    quiet: bool = False  # the console shows only warnings, errors and the final report (also: -q)
    paths: PathsConfig = field(default_factory=PathsConfig)
    library: LibraryConfig = field(default_factory=LibraryConfig)
    confirm: ConfirmConfig = field(default_factory=ConfirmConfig)
    correct: CorrectConfig = field(default_factory=CorrectConfig)
    export: ExportConfig = field(default_factory=ExportConfig)
    live: Any = None  # live=none | foxglove: {name, host, port} (lfd.app.runlog.live)
    cell: Any = None  # the simulated cell (table, boxes, robot), interpolated into source, scene and executor
    source: Any = None
    dtw: Any = None
    compute: Any = None
    selector: Any = None
    gmm: Any = None
    segmenter: Any = None
    perception: Any = None  # perception=truth | rgbd (interpolated into scene and source: ${perception})
    camera: Any = None  # the depth camera over the table: position, target, noise, ...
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
            store.store(group=slot, name=name, node=options_schema(slot, name, impl.cls), provider=impl.plugin)


def options_schema(slot: str, name: str, cls: type[Stage]) -> Any:
    """A structured config of ``cls``'s constructor defaults, typed like the constructor.

    So that ``dtw.window=abc`` is refused by Hydra at start-up, not by a raw
    traceback deep in the run. A parameter's type is its annotation when that is
    a plain type (``int``, ``float``, ``str``, ``bool``, optionally ``| None``),
    else the default's type; lists and dicts are lists and dicts of anything.
    """
    hints = _constructor_hints(cls)
    fields: list[tuple[str, Any, Any]] = [("name", str, field(default=name))]
    for key, value in cls.default_params().items():
        kind = _config_type(hints.get(key), value)
        if isinstance(value, (list, tuple)):
            fields.append((key, kind, field(default_factory=partial(list, list(value)))))
        elif isinstance(value, dict):
            fields.append((key, kind, field(default_factory=partial(dict, dict(value)))))
        elif value is None or isinstance(value, (bool, int, float, str)):
            fields.append((key, kind, field(default=value)))
    return make_dataclass(f"{cls.__name__}Options_{slot}_{name}", fields)


_PLAIN = (bool, int, float, str)


def _constructor_hints(cls: type[Stage]) -> dict[str, Any]:
    try:
        return typing.get_type_hints(cls.__init__)
    except Exception:  # an annotation that does not resolve: fall back to the defaults' types
        return {}


def _config_type(hint: Any, default: Any) -> Any:
    """The OmegaConf type of a parameter from its annotation ``hint`` and its ``default``."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    optional = type(None) in typing.get_args(hint) or default is None
    if hint in _PLAIN:
        base: Any = hint
    elif len(args) == 1 and args[0] in _PLAIN:
        base = args[0]
    elif isinstance(default, (list, tuple)):
        return list[Any]
    elif isinstance(default, dict):
        return dict[str, Any]
    elif isinstance(default, _PLAIN):
        base = type(default)
    else:
        return Any
    return base | None if optional else base


def stage_params(node: Any, slot: str = "stage") -> tuple[str, dict[str, Any]]:
    """Split a slot's config node into ``(name, constructor keyword arguments)``."""
    from omegaconf import OmegaConf

    if node is None or (hasattr(node, "get") and node.get("name") is None):
        from lfd.plugins import available

        names = available(slot) if slot in SLOTS else []
        raise PluginError(
            f"No {slot} implementation is chosen: expected the config group {slot!r} with a name (one of {names}), "
            f"received {'nothing (removed with ~' + slot + '?)' if node is None else 'a ' + slot + ' without name'}. "
            f"Choose one on the command line ({slot}=<name>), or drop the ~{slot} override."
        )
    if isinstance(node, dict):
        params = dict(node)
    else:  # a slot's DictConfig: a dict with str keys
        params = typing.cast("dict[str, Any]", OmegaConf.to_container(node, resolve=True))
    name = params.pop("name")
    params.pop("confirm", None)  # executor.confirm: lfd 0.1's place of the top-level confirm, not a parameter
    return name, params
