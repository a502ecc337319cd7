"""The typed schema of lfd's top-level config and the config options of plugins.

The slot groups (``source``, ``dtw``, ...) are YAML files in ``conf/<slot>/``;
each holds ``name`` (the registered implementation) and that implementation's
constructor arguments, which :func:`lfd.plugins.create` checks. The top-level
keys are typed here, so that ``seed=abc`` or ``stage=nope`` is refused by Hydra
before anything runs.
"""

from __future__ import annotations

import os
import typing
from dataclasses import dataclass, field, make_dataclass
from enum import Enum
from functools import partial
from importlib import resources
from pathlib import Path
from typing import Any

from lfd.app.confirm import ConfirmConfig, ConfirmMode  # noqa: F401 (ConfirmMode: its old place)
from lfd.errors import ParameterError, PluginError
from lfd.io.library_schema import MAX_VERSION
from lfd.params import Interval, Options, check_param
from lfd.stages import SLOTS, Stage

#: samples of the learned trajectory: at least 2; at most 100,000 (39 MB of covariances per arm)
N_POINTS = [Interval(int, 2, 100_000)]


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
    """``stage=correct``: the action to show again (:mod:`lfd.app.correct_command`)."""

    arm: str | None = None
    action: str | None = None  # a kind (approach, grasp, carry, release, retreat) or an index of the task's actions
    version: int | None = None  # None: the version stage=online uses
    path: str | None = None  # None: the live source (source=sim) records the correction
    blend_s: float = 0.5


class ExportFormat(str, Enum):
    """``stage=export export.format=...`` (:mod:`lfd.app.export_command`)."""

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
    dwell_s: float = 0.4  # wait at each gripper switch


@dataclass
class ExportConfig:
    """``stage=export``: the format, where to, and each format's options."""

    format: ExportFormat = ExportFormat.csv
    path: str | None = None  # None: <run directory>/export
    overwrite: bool = False  # replace an earlier export there (else refused); lfd.io.export_target
    frame: str = "world"  # the frame_id of the exported poses (ros2)
    rate_hz: float = 25.0  # points per second of the exported joint trajectory (ros2)
    fps: float | None = None  # frames per second of a LeRobot dataset; None: the recordings' rate
    urscript: URScriptConfig = field(default_factory=URScriptConfig)


@dataclass
class LfdConfig:
    """Top-level keys. The slot groups are free-form here and checked by ``lfd.create``."""

    stage: StageName = StageName.all
    seed: int = 0
    task: str | None = None  # None: derived from the source (sim -> assembly, files -> the file's stem, ...)
    figures: Any = True  # true | false | {enabled, format: png|svg|pdf} (lfd.app.figures.figure_settings)
    n_points: int = 400  # checked against N_POINTS at start-up (check_config)
    quiet: bool = False  # the console shows only warnings, errors and the final report (also: -q)
    paths: PathsConfig = field(default_factory=PathsConfig)
    library: LibraryConfig = field(default_factory=LibraryConfig)
    confirm: ConfirmConfig = field(default_factory=ConfirmConfig)
    correct: CorrectConfig = field(default_factory=CorrectConfig)
    export: ExportConfig = field(default_factory=ExportConfig)
    live: Any = None  # live=none | foxglove: {name, host, port} (lfd.app.live)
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


#: The ranges of the top-level options that a type cannot say: key -> (constraints, how to fix it).
#: Each is checked at start-up (:func:`check_config`), whatever the stage, before any data is loaded.
OPTION_RANGES: dict[str, tuple[list[Any], str]] = {
    "n_points": (N_POINTS, "Set n_points=<samples of the learned trajectory> (400 by default)."),
    # versions up to the library's MAX_VERSION (SQLite's integers end at 2**63 - 1)
    "library.version": ([Interval(int, 1, MAX_VERSION), None], "Set library.version=<a stored version, 1 or more>."),
    "confirm.timeout_s": (
        [Interval(float, 0, 7 * 86400, closed="right"), None],
        "Set confirm.timeout_s=<seconds to wait for the decision>, or null to wait.",
    ),
    "correct.version": (
        [Interval(int, 1, MAX_VERSION), None],
        "Set correct.version=<a stored version>, or leave it out.",
    ),
    "correct.blend_s": (
        [Interval(float, 0, 60)],
        "Set correct.blend_s=<seconds of cross-fade at each end of the corrected part> (0.5 by default).",
    ),
    "export.rate_hz": ([Interval(float, 0, 10_000, closed="right")], "Set export.rate_hz=<points per second> (25)."),
    "export.fps": ([Interval(float, 0, 10_000, closed="right"), None], "Set export.fps=<frames per second>, or null."),
    "export.urscript.motion": ([Options(("movel", "servoj"))], "Set export.urscript.motion=movel or servoj."),
    "export.urscript.gripper_output": ([Interval(int, 0, 7)], "Set export.urscript.gripper_output=<0 to 7>."),
    "export.urscript.speed": ([Interval(float, 0, 3, closed="right")], "Set export.urscript.speed=<m/s> (0.25)."),
    "export.urscript.acceleration": (
        [Interval(float, 0, 15, closed="right")],
        "Set export.urscript.acceleration=<m/s^2> (0.5).",
    ),
    "export.urscript.blend_m": ([Interval(float, 0, 0.5)], "Set export.urscript.blend_m=<metres> (0.005)."),
    "export.urscript.step_m": ([Interval(float, 0, 1, closed="right")], "Set export.urscript.step_m=<metres> (0.01)."),
    "export.urscript.dwell_s": ([Interval(float, 0, 60)], "Set export.urscript.dwell_s=<seconds> (0.4)."),
}


def check_config(cfg: Any, tty: bool | None = None) -> None:
    """Every option checked at start-up, before anything runs or any data is loaded, whatever the stage.

    The top-level options' ranges (:data:`OPTION_RANGES`), the figures, the task name, the green light
    (``confirm=ask`` needs a terminal where the stage asks), and every slot's stage object built from
    its options, so that ``dtw.window=-1`` is refused at once, also under ``stage=library``.
    """
    from lfd.app.confirm import check_confirm_can_ask, confirm_choice
    from lfd.app.figures import figure_settings
    from lfd.app.library_command import check_task_option

    for key, (constraints, fix) in OPTION_RANGES.items():
        value = _option(cfg, key)
        if value is _MISSING:
            continue
        try:
            check_param("lfd's config", key, getattr(value, "value", value), constraints)  # an Enum: its value
        except ParameterError as exc:
            raise ParameterError(f"{exc} {fix}") from None
    if "figures" not in cfg:  # a partial config (a test's): only its own keys are checked
        return
    figure_settings(cfg.figures)
    check_task_option(cfg)  # task=../x: refused before any data is loaded
    stage = str(getattr(cfg.stage, "value", cfg.stage))
    if stage in ("online", "all"):
        choice = confirm_choice(cfg)
        check_confirm_can_ask(choice, tty)
        if choice == "console":
            from lfd.app.console_settings import console_settings

            console_settings(cfg.confirm)
    check_stage_options(cfg)


_MISSING = object()


def _option(cfg: Any, key: str) -> Any:
    """``cfg``'s value at the dotted ``key``, or ``_MISSING`` where a partial config leaves it out."""
    node: Any = cfg
    for part in key.split("."):
        if not hasattr(node, "get") or part not in node:
            return _MISSING
        node = node.get(part)
    return node


def check_stage_options(cfg: Any) -> None:
    """Build every configured slot's stage object once: unknown keys and bad values are refused now."""
    from lfd.plugins import create

    for slot in SLOTS:
        node = cfg.get(slot) if hasattr(cfg, "get") else None
        if node is None:
            continue  # removed with ~slot: refused by the stage that needs it, with its own message
        name, params = stage_params(node, slot)
        create(slot, name, **params)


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


def run_paths(cfg: Any) -> tuple[Path, Path]:
    """The recordings store and the library, after every interpolation of the config resolved."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        OmegaConf.to_container(cfg, resolve=True)  # every ${...} now, before anything runs
        paths = {key: str(cfg.paths[key]) for key in ("root", "recordings", "library")}
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or "?"
        why = str(getattr(exc, "msg", None) or exc).splitlines()[0]
        raise ParameterError(
            f"The config cannot be resolved at {key!r}: {why}. Expected every "
            "${...} interpolation to resolve: set the environment variable it names, or give it a default "
            "(${oc.env:NAME,default}), or set the key itself (e.g. paths.root=<folder>)."
        ) from None
    for key, value in paths.items():
        check_path(f"paths.{key}", value)
    return Path(paths["recordings"]).absolute(), Path(paths["library"]).absolute()


def check_path(key: str, value: str) -> None:
    """Refuse an empty path (it would put the store at the file-system root) or one the OS cannot name."""
    if not value.strip():
        raise ParameterError(
            f"{key} is empty: expected a folder or file path, received {value!r} (an empty paths.root puts the "
            f"recordings store at /recordings). Set {key}=<path>, or leave it out for the default."
        )
    try:
        os.stat(value)
    except (FileNotFoundError, NotADirectoryError):
        pass  # created when needed, or refused with its own message by the store or the library
    except OSError as exc:  # a name too long, a symlink loop, no permission to look
        raise ParameterError(
            f"{key}={value[:80]!r}{'...' if len(value) > 80 else ''} cannot be used: expected a path the operating "
            f"system accepts, received one it refuses ({exc.strerror or exc}). Choose a shorter or reachable path."
        ) from None
