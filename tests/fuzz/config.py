"""Bad command lines: CLI overrides composed with Hydra's compose API, then run and built as the CLI does.

Each case is a list of 1-3 overrides (``key=value``, ``~group``, ``+key=...``, interpolations
that cannot resolve, values of the wrong type or range, malformed syntax), composed with
``hydra.compose`` on lfd's config module (as ``python -m lfd`` composes it, without a
subprocess, to stay fast), and then:

1. run through :func:`lfd.app.cli.run` with ``stage=library`` (fast; it resolves the config,
   checks it, creates the run directory, sometimes under a file, and writes ``summary.json``);
   exit status 1 ("internal error: a bug in lfd") or an exception out of ``run`` is a failure,
   and so is a missing ``summary.json`` in a run directory that could be created;
2. when that run got past its start-up (exit status 0), every slot's stage built with the flow's
   own ``Run.build`` (:func:`lfd.app.config.stage_params` and :func:`lfd.create`).

Accepted: ``LfdError``, Hydra's own compact errors (``ConfigCompositionException``,
``MissingConfigException``, ``OverrideParseException``: Hydra prints them without a traceback),
and any other composition error that lfd's CLI reports as a clear error with exit status 2
(``lfd.app.cli._report_hydra_error``, asked case by case).
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from lfd.stages import CONTRACTS, SLOTS
from tests.fuzz import Input, Kind

Generator = Callable[[np.random.Generator, Path], Input]

VALUES = [
    "",
    "abc",
    "-3",
    "0",
    "-1",
    "1e8",
    "100000000",
    "1e309",
    "nan",
    "inf",
    "-inf",
    "null",
    "[]",
    "{}",
    "[1,2",
    "[1,2]",
    "{a:1}",
    "true",
    "1.5",
    "2**62",
    "9223372036854775808",
    "'quoted'",
    '"x"',
    "???",
    "\u0661\u0662",
    "${oc.env:LFD_FUZZ_UNSET}",
    "${oc.env:LFD_FUZZ_UNSET,7}",
    "${nope}",
    "${nope.nope}",
    "${paths.root}",
    "${oc.decode:'[1'}",
    "${oc.create:x}",
    "${now:%Y}",
    "${oc.select:nope}",
    "\\${x}",
    "${",
    "}",
    "x" * 5000,
    "a b",
    "a=b",
    "~",
    "@x",
    "%",
    "$HOME",
    "../..",
    "/dev/null",
    "null,1",
    "1,2,3",
]
SYNTAX = [
    "~{group}",
    "~{key}",
    "+{key}=1",
    "++{key}=1",
    "+nope=1",
    "++nope.deeper=x",
    "{key}=",
    "{key}",
    "={value}",
    "{key}=={value}",
    "{group}=",
    "{group}=nope",
    "{group}=[a,b]",
    "~{group}={option}",
    "{key}=${{oc.env:LFD_FUZZ_UNSET}}",
    "{key}.nope=1",
    "{group}/{option}={option}",
    "override {group}={option}",
    "{key}={value},{value}",
    "hydra.run.dir=x",
    "hydra/launcher=nope",
    "+hydra.job.chdir=true",
    "{key}=${{{key}}}",
    "paths.root=${{oc.env:LFD_FUZZ_UNSET}}",
    "paths.library=${{paths.library}}",
    "n_points={value}",
    "seed={value}",
    "stage={bad_stage}",
    "library.action={bad_stage}",
    "library.version={value}",
    "confirm={value}",
    "confirm.mode={value}",
]
BAD_STAGES = ["nope", "", "LEARN", "all,learn", "library ", "1"]


@lru_cache(maxsize=1)
def _context() -> dict[str, Any]:
    """Hydra initialised once per process on lfd's config module; the keys and groups to draw from."""
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from lfd.app.config import register_configs

    register_configs()
    initialize_config_module(config_module="lfd.conf", version_base="1.3").__enter__()  # for the whole process
    cfg = compose(config_name="config", overrides=["stage=library"])
    keys: dict[str, str] = {}

    def walk(node: Any, prefix: str) -> None:
        for k in node:
            full = f"{prefix}{k}"
            value = node._get_node(k)
            if OmegaConf.is_dict(value):
                walk(value, full + ".")
            elif OmegaConf.is_list(value):
                keys[full] = "list"
            else:
                raw = value._value()
                keys[full] = "interpolation" if OmegaConf.is_interpolation(node, k) else type(raw).__name__

    walk(cfg, "")
    from lfd.app.config import shipped_options

    groups = {slot: sorted(shipped_options(slot)) for slot in (*SLOTS, "confirm")}
    keys = {k: v for k, v in keys.items() if not k.startswith(("stage", "hydra"))}
    return {"keys": keys, "names": sorted(keys), "groups": groups}


# values of the key's own type that a stage must check: ranges, extremes, empty, odd paths
TYPED = {
    "int": ["0", "-3", "-1", "1", "2", "100000000", "9223372036854775807", "1e8", "null"],
    "float": ["0", "-1.0", "1e-300", "1e300", "nan", "inf", "-inf", "0.5", "1e-12", "null"],
    "bool": ["true", "false", "1", "yes", "null"],
    "str": ["", "x", "nope", "../..", "/dev/null", "${oc.env:LFD_FUZZ_UNSET}", "null", "A", "left", "é"],
    "list": ["[]", "[1]", "[a,b]", "[0,0]", "[1,2,3,4,5,6,7,8]", "[-1]", "[[1]]", "null", "[1e300]"],
    "NoneType": ["1", "x", "[]", "null", "-1"],
    "interpolation": ["", "x", "${oc.env:LFD_FUZZ_UNSET}", "${nope}", "1"],
}


def _override(rng: np.random.Generator) -> str:
    ctx = _context()
    group = str(rng.choice(sorted(ctx["groups"])))
    options = ctx["groups"][group] or ["nope"]
    key = str(rng.choice(ctx["names"]))
    typed = TYPED.get(ctx["keys"][key], VALUES)
    if rng.random() < 0.25:
        form = SYNTAX[int(rng.integers(len(SYNTAX)))]
    elif rng.random() < 0.15:
        form = "{group}={option}"
    else:
        form = "{key}={value}"
    value = typed[int(rng.integers(len(typed)))] if rng.random() < 0.7 else VALUES[int(rng.integers(len(VALUES)))]
    return form.format(
        key=key, value=value, group=group, option=str(rng.choice(options)), bad_stage=str(rng.choice(BAD_STAGES))
    )


def _run_dir(rng: np.random.Generator, folder: Path) -> Path:
    """Where the run writes: a new folder, one under a file, an existing file, or one in a read-only folder."""
    action = int(rng.integers(6))
    if action == 0:
        (folder / "afile").write_text("x")
        return folder / "afile" / "run"
    if action == 1:
        (folder / "run").write_text("x")
        return folder / "run"
    if action == 2:
        (folder / "ro").mkdir()
        (folder / "ro").chmod(0o555)
        return folder / "ro" / "run"
    return folder / "runs" / "run"


def _case(rng: np.random.Generator, folder: Path, library: bool = True) -> Input:
    """1-3 fuzzed overrides after ``stage=library`` with an action, a task and a library in the case's folder."""
    from tests.fuzz.library import base_library

    overrides = [_override(rng) for _ in range(int(rng.integers(1, 4)))]
    base = [
        "stage=library",
        f"library.action={rng.choice(['list', 'show', 'delete', 'list'])}",
        f"library.task={rng.choice(['assembly', 'stack', 'nope'])}",
        f"paths.root={folder / 'store'}",
    ]
    if library:
        (folder / "store").mkdir()
        (folder / "store" / "library.sqlite").write_bytes(base_library())
    return Input({"overrides": base + overrides, "run_dir": _run_dir(rng, folder)})


def _paths_case(rng: np.random.Generator, folder: Path) -> Input:
    """``paths.*`` that cannot be used: names too long, a file where a folder must be, a FIFO or a folder as
    the library, devices, unset variables; with a real library under the default place."""
    import os

    made = _case(rng, folder)
    (folder / "afile").write_text("x")
    os.mkfifo(folder / "pipe")
    (folder / "adir").mkdir()
    key = str(rng.choice(["paths.root", "paths.library", "paths.recordings"]))
    value = str(
        rng.choice(
            [
                str(folder / ("x" * 300)),  # one name over NAME_MAX (255)
                str(folder / "/".join(["d" * 200] * 25)),  # a path over PATH_MAX (4096)
                str(folder / "afile" / "below"),
                str(folder / "pipe"),
                str(folder / "adir"),
                "/dev/null",
                "/proc/self/status",
                "${oc.env:LFD_FUZZ_UNSET}",
                "''",
                str(folder / "afile"),
            ]
        )
    )
    made.target["overrides"] = [*made.target["overrides"][:4], f"{key}={value}"]
    return made


def compose_as_the_cli(overrides: list[str]) -> Any:
    """The config Hydra's compose API makes of ``overrides``; a composition error judged as the CLI says it."""
    from hydra import compose

    _context()
    try:
        return compose(config_name="config", overrides=overrides)
    except Exception as exc:
        _as_the_cli_says(exc, overrides)
        raise


def compose_and_run(target: dict[str, Any]) -> dict[str, Any]:
    """Compose, run ``stage=library`` in-process, build every slot; what happened, for :func:`valid`."""
    from types import SimpleNamespace

    from lfd.app import cli
    from lfd.app.run import Run

    cfg = compose_as_the_cli(target["overrides"])
    run_dir: Path = target["run_dir"]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
        status = cli.run(cfg, run_dir)
    # a run that got past its start-up builds its stages with the flow's own Run.build (it reads only the
    # config): every slot, as a learn or online stage would (a refused start-up stops before that)
    built = {slot: Run.build(SimpleNamespace(cfg=cfg), slot) for slot in SLOTS} if status == 0 else {}  # type: ignore[arg-type]
    return {"status": status, "stderr": err.getvalue(), "run_dir": run_dir, "built": built}


class CommandLineRefused(Exception):
    """A command line that ``python -m lfd`` refuses with a clear message and exit status 2 (its text)."""


def _as_the_cli_says(exc: Exception, overrides: list[str]) -> None:
    """Raise :class:`CommandLineRefused` when lfd's CLI reports this composition error clearly (exit status 2).

    ``python -m lfd`` turns what Hydra raises while composing into one message and exit
    status 2 (``lfd.app.cli._report_hydra_error``); where that function is missing, only
    Hydra's compact errors are clear (Hydra prints them without a traceback), as before.
    """
    from lfd.app import cli

    report = getattr(cli, "_report_hydra_error", None)
    if report is None:
        return
    with contextlib.redirect_stderr(io.StringIO()) as err:
        try:
            report(exc, overrides)
            code: object = None
        except SystemExit as stop:
            code = stop.code
    if code == 2:
        raise CommandLineRefused(err.getvalue().strip()) from exc


def valid(result: dict[str, Any]) -> bool | tuple[str, str]:
    """``refused`` when the run ended with a clear error (exit status 2 or 3), True when it succeeded."""
    status, run_dir = result["status"], result["run_dir"]
    said = next((line for line in result["stderr"].splitlines() if "internal error" in line), result["stderr"])
    assert status != 1, f"the run ended as an internal error (a bug in lfd): {said[:240]}"
    assert status in (0, 2, 3), f"unexpected exit status {status}"
    created = run_dir.is_dir()
    assert not created or (run_dir / "summary.json").is_file(), "the run directory has no summary.json"
    for slot, stage in result["built"].items():
        assert isinstance(stage, CONTRACTS[slot]), f"{slot}: built {type(stage).__name__}"
    return ("refused", result["stderr"].strip()[-300:]) if status else True


def kinds() -> dict[str, Kind]:
    from hydra.errors import CompactHydraException

    return {
        "config": Kind(
            "config",
            {
                "overrides": _case,
                "no-library": lambda rng, folder: _case(rng, folder, library=False),
                "paths": _paths_case,
            },
            compose_and_run,
            valid,
            accepted=(CompactHydraException, CommandLineRefused),
            names_file=False,
            timeout_s=60.0,
        )
    }
