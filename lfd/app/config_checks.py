"""The checks of a composed config at start-up, before anything runs or any data is loaded.

:func:`check_options`: the ranges of the top-level options that a type cannot say
(:data:`OPTION_RANGES`), the figures, the task name, the green light, and every slot's stage
object built from its options; :func:`resolved_paths`: the recordings store and the library,
every interpolation resolved and each path one the operating system accepts.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from lfd.app.config import stage_params
from lfd.errors import ParameterError
from lfd.io.library_schema import MAX_VERSION
from lfd.learning.arms import N_POINTS
from lfd.params import Interval, Options, check_param
from lfd.stages import SLOTS

__all__ = ["OPTION_RANGES", "check_options", "check_stage_options", "resolved_paths", "check_path"]


#: The ranges of the top-level options that a type cannot say: key -> (constraints, how to fix it).
#: Each is checked at start-up (:func:`check_options`), whatever the stage, before any data is loaded.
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
    "export.urscript.lookahead_s": (
        [Interval(float, 0.03, 0.2)],
        "Set export.urscript.lookahead_s=<servoj lookahead time, 0.03 to 0.2 s> (0.1).",
    ),
    "export.urscript.gain": ([Interval(int, 100, 2000)], "Set export.urscript.gain=<servoj gain, 100 to 2000> (300)."),
    "export.controller": (
        [Options(("cb3", "e-series"))],
        "Set export.controller=cb3 (125 Hz) or e-series (500 Hz).",
    ),
    "export.speed_scale": (
        [Interval(float, 0, 1, closed="right")],
        "Set export.speed_scale=<share of the joint limits, above 0 and at most 1> (0.5).",
    ),
}


def check_options(cfg: Any, tty: bool | None = None) -> None:
    """Every option checked at start-up, before anything runs or any data is loaded, whatever the stage.

    The top-level options' ranges (:data:`OPTION_RANGES`), the figures, the task name, the green light
    (``confirm=ask`` needs a terminal where the stage asks), and every slot's stage object built from
    its options, so that ``dtw.window=-1`` is refused at once, also under ``stage=library``.
    """
    from lfd.app.commands.library import check_task_option
    from lfd.app.console.confirm import check_confirm_can_ask, confirm_choice
    from lfd.app.figures.learning import figure_settings

    for key, (constraints, fix) in OPTION_RANGES.items():
        value = _option(cfg, key)
        if value is _MISSING:
            continue
        try:
            check_param("lfd's config", key, getattr(value, "value", value), constraints)  # an Enum: its value
        except ParameterError as exc:
            raise ParameterError(f"{exc} {fix}") from None
    start = _option(cfg, "export.start")  # per arm a joint configuration: its form now, its size at export
    if start is not _MISSING:
        from lfd.app.commands.export import check_start_option

        check_start_option(start)
    if "figures" not in cfg:  # a partial config (a test's): only its own keys are checked
        return
    figure_settings(cfg.figures)
    check_task_option(cfg)  # task=../x: refused before any data is loaded
    stage = str(getattr(cfg.stage, "value", cfg.stage))
    choice = confirm_choice(cfg)
    if choice == "console":  # its values whatever the stage; its extra and the terminal only where it asks
        from lfd.app.console.settings import check_console_options, console_settings

        check_console_options(cfg.confirm)
    if stage in ("online", "all"):
        check_confirm_can_ask(choice, tty)
        if choice == "console":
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


def resolved_paths(cfg: Any) -> tuple[Path, Path]:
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
