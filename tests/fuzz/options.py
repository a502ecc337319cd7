"""Hostile option values at start-up: every top-level option, under every stage, refused with exit status 2.

Each case sets one to three of lfd's top-level options (``n_points``, ``seed``, ``library.*``,
``correct.*``, ``export.*``, ``export.urscript.*``, ``confirm.*`` of each confirm group) to a
hostile value (``inf``, ``nan``, ``-1``, ``0``, ``1e309``, huge and 5,000-digit integers,
strings, lists, mappings, ``null``), with a stage among all seven, composes it with Hydra's
compose API and runs it through :func:`lfd.app.cli.run` with the flow itself replaced by a
stub (``lfd.app.perform.perform``): what is judged is the start-up alone (``resolved_paths``,
``check_options``), fast, with no data loaded and nothing taught or executed.

The verdict (:func:`valid`): never exit status 1 or an exception other than Hydra's compact
composition errors; a value that this module's own oracle (:data:`SPEC`, written from the
README and ``conf/config.yaml``, not from lfd's checks) calls out of range or of the wrong
type must be refused at start-up (exit status 2, or refused while composing): accepting it
(the stub reached, exit status 0) is ``invalid``.
"""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np

from tests.fuzz import Input, Kind

Generator = Callable[[np.random.Generator, Path], Input]
STAGES = ("all", "acquire", "learn", "online", "library", "correct", "export")
CONFIRMS = ("auto", "yes", "no", "console")
INF = math.inf

#: key -> (type, low, high, low open, high open, optional, confirm groups that have it); enums list their values
SPEC: dict[str, tuple[Any, ...]] = {
    "n_points": ("int", 2, 100_000, False, False, False, None),
    "seed": ("int", 0, INF, False, False, False, None),
    "library.version": ("int", 1, INF, False, False, True, None),
    "library.action": ("enum", ("list", "show", "delete", "activate"), False, None),
    "correct.version": ("int", 1, INF, False, False, True, None),
    "correct.blend_s": ("float", 0, 60, False, False, False, None),
    # correct.arm is not here: arms are named by the data (a task learned from files may have others than left
    # and right), so an arm the task does not have is refused with the task's arms once it is read (exit 2)
    "export.format": ("enum", ("csv", "ros2", "urscript", "lerobot"), False, None),
    "export.overwrite": ("bool", None),
    "export.rate_hz": ("float", 0, 10_000, True, False, False, None),
    "export.fps": ("float", 0, 10_000, True, False, True, None),
    "export.urscript.motion": ("enum", ("movel", "servoj"), False, None),
    "export.urscript.gripper_output": ("int", 0, 7, False, False, False, None),
    "export.urscript.speed": ("float", 0, 3, True, False, False, None),
    "export.urscript.acceleration": ("float", 0, 15, True, False, False, None),
    "export.urscript.blend_m": ("float", 0, 0.5, False, False, False, None),
    "export.urscript.step_m": ("float", 0, 1, True, False, False, None),
    "export.urscript.dwell_s": ("float", 0, 60, False, False, False, None),
    "confirm.timeout_s": ("float", 0, 7 * 86400, True, False, True, CONFIRMS),
    "confirm.allow_predicted_failure": ("bool", ("yes",)),
    "confirm.port": ("int", 0, 65_535, False, False, False, ("console",)),
    "confirm.open_browser": ("enum", ("auto", True, False), False, ("console",)),
    # free text: no expectation but "no internal error"
    "correct.action": ("free", None),
    "correct.path": ("free", None),
    "export.frame": ("free", None),
    "confirm.host": ("free", ("console",)),
}

VALUES = [
    "inf",
    "-inf",
    "nan",
    "-1",
    "0",
    "-0.0",
    "1e309",
    "-1e309",
    "1e300",
    "1e-320",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775809",
    "99999999999999999999999999999",
    "1" + "0" * 5000,
    "abc",
    "''",
    "' '",
    "[]",
    "[1,2]",
    "[inf]",
    "{a:1}",
    "{}",
    "null",
    "true",
    "false",
    "1.5",
    "0.0001",
    "100001",
    "65536",
    "8",
    "61",
    "3.0000001",
    "0x10",
    "1_000",
    "'1e3'",
    "'nan'",
    "\u0661\u0662",
    "${oc.env:LFD_FUZZ_UNSET,nan}",
    "${oc.decode:'1e309'}",
    "${oc.decode:'[1]'}",
]


def parsed(value: str) -> Any:
    """The value Hydra's override parser makes of ``value`` (what the config will hold), or a marker."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    if value.startswith("${"):
        return _UNKNOWN
    try:
        return OverridesParser.create().parse_override(f"k={value}").value()
    except Exception:
        return _UNKNOWN


_UNKNOWN = object()


def must_refuse(key: str, value: Any, confirm: str) -> bool:
    """This module's oracle: is ``value`` out of ``key``'s documented range or of the wrong type?"""
    spec = SPEC[key]
    kind = spec[0]
    if value is _UNKNOWN or kind == "free":
        return False
    if kind == "bool":
        return (
            value is None
            or isinstance(value, (list, dict, float))
            or (isinstance(value, str) and value.lower() not in _BOOLS)
        )
    if kind == "enum":
        options, optional = spec[1], spec[2]
        if value is None:
            return not optional
        return not any(value == o and type(value) is type(o) for o in options) and str(value) not in map(str, options)
    optional = spec[5]
    if value is None:
        return not optional
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        number = _number(value) if isinstance(value, str) else None
        return number is None or _bad(number, spec)
    if kind == "int" and isinstance(value, float) and not value.is_integer():
        return True
    return _bad(value, spec)


_BOOLS = {"true", "false", "yes", "no", "on", "off", "1", "0", "y", "n"}


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _bad(value: float, spec: tuple[Any, ...]) -> bool:
    low, high, low_open, high_open = spec[1:5]
    if not math.isfinite(value) or abs(value) >= 2**63:
        return True
    return value < low or value > high or (low_open and value == low) or (high_open and value == high)


def _options_case(rng: np.random.Generator, folder: Path) -> Input:
    confirm = str(rng.choice(CONFIRMS))
    stage = str(rng.choice(STAGES))
    keys = [k for k, spec in SPEC.items() if spec[-1] is None or confirm in spec[-1]]
    chosen = [str(k) for k in rng.choice(keys, size=int(rng.integers(1, 4)), replace=False)]
    settings = [(k, VALUES[int(rng.integers(len(VALUES)))]) for k in chosen]
    home = folder / "home"
    overrides = [f"stage={stage}", f"confirm={confirm}", f"paths.root={home}", "figures=false"]
    overrides += [f"{k}={v}" for k, v in settings]
    hostile = [f"{k}={v[:40]}" for k, v in settings if must_refuse(k, parsed(v), confirm)]
    run_dir = folder / "run"
    return Input(
        {"overrides": overrides, "run_dir": run_dir, "hostile": hostile},
        allowed=(run_dir, home),
    )


def compose_and_start(target: dict[str, Any]) -> dict[str, Any]:
    """Compose; run with the flow replaced by a stub (only the start-up is performed); what happened."""

    from lfd.app import cli
    from tests.fuzz.config import compose_as_the_cli

    cfg = compose_as_the_cli(target["overrides"])
    reached: list[bool] = []

    def stub(run: Any) -> int:
        reached.append(True)
        return 0

    with (
        mock.patch("lfd.app.perform.perform", stub),
        contextlib.redirect_stdout(io.StringIO()) as out,
        contextlib.redirect_stderr(io.StringIO()) as err,
    ):
        status = cli.run(cfg, target["run_dir"])
    return {**target, "status": status, "stderr": err.getvalue(), "stdout": out.getvalue(), "reached": bool(reached)}


def valid(result: dict[str, Any]) -> bool | tuple[str, str]:
    status, stderr = result["status"], result["stderr"]
    said = next((line for line in stderr.splitlines() if "internal error" in line), stderr)
    assert status != 1, f"start-up ended as an internal error (a bug in lfd): {said[-300:]}"
    assert status in (0, 2), f"unexpected exit status {status} at start-up: {stderr[-200:]}"
    assert "Traceback" not in stderr, f"a traceback on stderr: {stderr[-300:]}"
    stage = next(o for o in result["overrides"] if o.startswith("stage="))
    if result["hostile"]:
        assert status == 2, f"accepted at start-up ({stage}): {result['hostile']}"
        assert not result["reached"], "refused, but after the start-up"
    return ("refused", stderr.strip()[-300:]) if status else True


def kinds() -> dict[str, Kind]:
    from hydra.errors import CompactHydraException

    from tests.fuzz.config import CommandLineRefused

    return {
        "options": Kind(
            "options",
            {"values": _options_case},
            compose_and_start,
            valid,
            accepted=(CompactHydraException, CommandLineRefused),
            names_file=False,
            timeout_s=60.0,
        )
    }
