"""Hostile task names and export paths: ``stage=export|learn|correct|library`` run in-process, nothing written outside.

Each case composes a command line with Hydra's compose API (as ``python -m lfd`` does) and runs
it through :func:`lfd.app.cli.run`, with ``paths.root`` a home folder in the case's folder that
holds a task library with the synthetic assembly task (``tests/online/synthetic_task.py``) and
tasks an older lfd stored under path-like names (``../../../sentinel/pwn``, the sentinel's
absolute path, ``a\\..\\b``), and two recordings for ``export.format=lerobot``.

- ``name``: ``task=`` / ``library.task=`` values with ``../``, absolute paths, ``/``, ``\\``,
  NUL, control characters, over-long, unicode, ``.``/``..``, empty, under every stage that
  takes a name;
- ``stored``: exports of the stored path-like names (accepted: the library holds them);
- ``path``: ``export.path`` values that are an existing file, ``/dev/null``, a path through a
  file, over-long components, a non-empty folder (refused unless ``export.overwrite=true``),
  a folder with symlinks planted where the export's files go, pointing into the sentinel.

The verdict (:func:`valid`): exit status 0, 2 or 3, never 1 (internal error) or an exception;
``summary.json`` in the run directory; a path-like name given on the command line refused with
the task-name message; and (the harness's ``outside`` verdict) nothing created, changed or
removed anywhere but the run directory, the home folder and ``export.path``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from tests.fuzz import Input, Kind, foreign_bytes, sentinel

Generator = Callable[[np.random.Generator, Path], Input]
FORMATS = ("csv", "csv", "csv", "urscript", "urscript", "lerobot", "ros2")  # ros2 plans with pybullet: 3-4 s


def _names(sentry: Path, folder: Path) -> list[str]:
    """Task names a hostile user types: paths, separators, NUL, control characters, long, unicode, dots."""
    return [
        "../x",
        "../../../sentinel/pwn",
        "../" * 12 + "tmp/lfd-fuzz-escaped",
        str(sentry / "pwn"),
        str(sentry),
        "/",
        "//",
        "/dev/null",
        "a/b",
        "a/../../b",
        "..\\..\\sentinel\\pwn",
        "a\\b",
        "C:\\Windows\\x",
        "a\x00b",
        "\x00",
        "a\nb",
        "a\rb",
        "a\tb",
        "\x1b[31mred",
        ".",
        "..",
        "...",
        ".hidden",
        "-rf",
        "a..b",
        "",
        " ",
        "a b",
        "x" * 65,
        "x" * 300,
        "x" * 5000,
        "é",
        "ｔａｓｋ",  # noqa: RUF001 (fullwidth letters)
        "task\u202e",
        "\u0661\u0662",
        "\U0001f916",
        "\ud800",
        "a%2F..%2Fb",
        "~",
        "~/x",
        "$HOME",
        "*",
        "a:b",
        "con",
        "assembly/",
        "assembly\x00../../x",
        str(folder / "home" / "library.sqlite"),
    ]


def path_like(name: str) -> bool:
    """This harness's own oracle: a name that is no safe file-name component, which lfd must refuse when typed."""
    return name != "" and (  # '' is the option left empty: the default name, as null
        name in (".", "..")
        or ".." in name
        or any(c in name for c in "/\\\x00")
        or any(ord(c) < 32 for c in name)
        or not name.isascii()
        or len(name.encode("utf-8", "surrogateescape")) > 255
    )


@lru_cache(maxsize=4)
def _library_bytes(sentry: str) -> bytes:
    """A task library with the assembly task and path-like names an older lfd stored (built once per sandbox)."""
    import tempfile

    from lfd.io.library import TaskLibrary
    from tests.online.synthetic_task import task

    base = task(seed=0, n_points=40)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "library.sqlite"
        with TaskLibrary(path) as lib:
            lib.add(base)
            for name in stored_names(Path(sentry)):
                lib.add(dataclasses.replace(base, name=name))
        return path.read_bytes()


def stored_names(sentry: Path) -> list[str]:
    return ["../../../sentinel/pwn", str(sentry / "pwn"), "a\\..\\..\\b", "..", "x/" * 40 + "deep"]


def _home(rng: np.random.Generator, folder: Path, sentry: Path) -> Path:
    from tests.fuzz.mcap import recording_bytes

    home = folder / "home"
    (home / "recordings").mkdir(parents=True)
    (home / "library.sqlite").write_bytes(_library_bytes(str(sentry)))
    for i in range(2):
        (home / "recordings" / f"rec-{i + 1:06d}-demo.mcap").write_bytes(recording_bytes(i, 12, False))
    return home


def _base(rng: np.random.Generator, folder: Path) -> tuple[list[str], Path, Path]:
    sentry = sentinel(folder)
    home = _home(rng, folder, sentry)
    return [f"paths.root={home}", "figures=false", "n_points=40"], home, sentry


def _made(folder: Path, overrides: list[str], home: Path, extra: tuple[Path, ...] = ()) -> Input:
    run_dir = folder / "run"
    return Input(
        {"overrides": overrides, "run_dir": run_dir},
        names=[],
        allowed=(run_dir, home, *extra),
        foreign=foreign_bytes(),
    )


def _quote(value: str) -> str:
    """``value`` as one Hydra override value (quoted; Hydra's escapes for the quote and the backslash)."""
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


def _name_case(rng: np.random.Generator, folder: Path) -> Input:
    """One hostile name where a name enters: task= (learn, correct, export), library.task= (library, export)."""
    overrides, home, sentry = _base(rng, folder)
    names = _names(sentry, folder)
    name = names[int(rng.integers(len(names)))]
    out = folder / "out"
    where = int(rng.integers(6))
    quoted = _quote(name)
    if where == 0:  # source=mcap on an empty folder: a name that passes is refused for no recordings, fast
        (folder / "empty").mkdir()
        extra = ["stage=learn", f"task={quoted}", "source=mcap", f"source.path={folder / 'empty'}"]
    elif where == 1:
        extra = [
            "stage=correct",
            f"task={quoted}",
            "correct.arm=left",
            "correct.action=carry",
            f"correct.path={folder / 'nope.mcap'}",
        ]
    elif where == 2:
        action = str(rng.choice(["show", "delete", "activate"]))
        extra = ["stage=library", f"library.action={action}", f"library.task={quoted}"]
        if action == "activate":
            extra.insert(1, "library.version=1")  # activate needs one: the name is what is judged
    elif where == 3:
        extra = ["stage=export", f"export.format={rng.choice(FORMATS[:5])}", f"library.task={quoted}"]
    elif where == 4:
        extra = ["stage=export", f"export.format={rng.choice(FORMATS)}", f"task={quoted}"]
    else:
        extra = ["stage=library", "library.action=list", f"task={quoted}"]
    if where in (3, 4):
        extra.append(f"export.path={out}")
    made = _made(folder, [*overrides, *extra], home, (out,))
    made.target["name"] = name
    made.target["name_key"] = "library.task" if any(e.startswith("library.task=") for e in extra) else "task"
    made.target["stage"] = extra[0].split("=", 1)[1]
    made.target["stored"] = name in stored_names(sentry)  # a name an older lfd stored: it still reads
    return made


def _stored_case(rng: np.random.Generator, folder: Path) -> Input:
    """Export a task an older lfd stored under a path-like name: allowed, and written only inside export.path."""
    overrides, home, sentry = _base(rng, folder)
    names = stored_names(sentry)
    name = names[int(rng.integers(len(names)))]
    out = folder / "out" / "a" / "b"
    fmt = str(rng.choice(FORMATS[:5]))
    extra = ["stage=export", f"export.format={fmt}", f"library.task={_quote(name)}", f"export.path={out}"]
    if rng.random() < 0.3:  # shown by stage=library instead
        extra = ["stage=library", "library.action=show", f"library.task={_quote(name)}"]
    return _made(folder, [*overrides, *extra], home, (out,))


def _plant(rng: np.random.Generator, out: Path, sentry: Path) -> None:
    """A non-empty folder at export.path: the export's own file names, hand-edited files, links into the sentinel."""
    out.mkdir(parents=True, exist_ok=True)
    own = [
        "assembly_v1.json",
        "assembly_v1_left.csv",
        "assembly_v1_left.npy",
        "assembly_v1_right.csv",
        "assembly_v1_right.script",
        "assembly_v1_left.script",
        "assembly_v1",
        "meta",
        "data",
        "notes.txt",
    ]
    for name in rng.choice(own, size=int(rng.integers(1, 5)), replace=False):
        what = int(rng.integers(5))
        target = out / str(name)
        if what == 0:
            target.write_text("hand-edited\n")
        elif what == 1:
            target.symlink_to(sentry / "victim.txt")
        elif what == 2:
            target.symlink_to(sentry / "sub")
        elif what == 3:
            target.symlink_to(sentry / "missing-file")
        else:
            target.mkdir()
            (target / "info.json").symlink_to(sentry / "victim.txt")


def _path_case(rng: np.random.Generator, folder: Path) -> Input:
    """export.path values that cannot or must not be written, with and without export.overwrite=true."""
    overrides, home, sentry = _base(rng, folder)
    (folder / "afile").write_text("a file, not a folder\n")
    action = int(rng.integers(12))
    out = folder / "out"
    allowed: tuple[Path, ...] = (out,)
    if action == 0:
        out = folder / "afile"
    elif action == 1:
        out = Path("/dev/null")
        allowed = ()
    elif action == 2:
        out = folder / "afile" / "below"
    elif action == 3:
        out = folder / ("x" * 300)
    elif action == 4:
        out = folder / "/".join(["d" * 200] * 25)
    elif action == 5:
        out = folder / "ro" / "out"
        (folder / "ro").mkdir()
        (folder / "ro").chmod(0o555)
    elif action == 6:  # a symlink loop on the way
        (folder / "loop").symlink_to(folder / "loop")
        out = folder / "loop" / "out"
    elif action == 7:
        out = folder / "out" / "."
        _plant(rng, folder / "out", sentry)
        allowed = (folder / "out",)
    else:
        _plant(rng, out, sentry)
    allowed = allowed if action in (1, 7) else (out,)
    fmt = str(rng.choice(FORMATS))
    extra = ["stage=export", f"export.format={fmt}", f"export.path={_quote(str(out))}"]
    if rng.random() < 0.5:
        extra.append("export.overwrite=true")
    return _made(folder, [*overrides, *extra], home, allowed)


def compose_and_run(target: dict[str, Any]) -> dict[str, Any]:
    """Compose the overrides (Hydra's compose API), run them with :func:`lfd.app.cli.run`; what happened."""

    from lfd.app import cli
    from tests.fuzz.config import compose_as_the_cli

    cfg = compose_as_the_cli(target["overrides"])
    run_dir: Path = target["run_dir"]
    with contextlib.redirect_stdout(io.StringIO()) as out, contextlib.redirect_stderr(io.StringIO()) as err:
        status = cli.run(cfg, run_dir)
    return {**target, "status": status, "stderr": err.getvalue(), "stdout": out.getvalue()}


def valid(result: dict[str, Any]) -> bool | tuple[str, str]:
    """Exit 0, 2 or 3 with a summary.json; a path-like name typed on the command line refused as a name."""
    status, run_dir, stderr = result["status"], result["run_dir"], result["stderr"]
    said = next((line for line in stderr.splitlines() if "internal error" in line), stderr)
    assert status != 1, f"the run ended as an internal error (a bug in lfd): {said[-300:]}"
    assert status in (0, 2, 3), f"unexpected exit status {status}: {stderr[-200:]}"
    assert not run_dir.is_dir() or (run_dir / "summary.json").is_file(), "the run directory has no summary.json"
    assert "Traceback" not in stderr, f"a traceback on stderr: {stderr[-300:]}"
    name = result.get("name")
    # a path-like name is refused where it enters, except where it names a task an older lfd stored under it:
    # the stages that read a stored task (correct, export, library) still find it (and never write by it)
    stored = result.get("stored") and result["stage"] in ("correct", "export", "library")
    if (
        name is not None
        and path_like(name)
        and not stored
        and not (result["stage"] == "library" and result["name_key"] == "task")
    ):
        key = result["name_key"]  # every place a name enters (stage=library's task= is not read by list)
        assert status == 2, f"{key}={name!r:.60} (stage={result['stage']}) was accepted: exit status {status}"
        assert "not a valid task name" in stderr, f"{key}={name!r:.60} refused for another reason: {stderr[-300:]}"
    return ("refused", stderr.strip()[-300:]) if status else True


def kinds() -> dict[str, Kind]:
    from hydra.errors import CompactHydraException

    from tests.fuzz.config import CommandLineRefused

    gens: dict[str, Generator] = {"name": _name_case, "stored": _stored_case, "path": _path_case}
    return {
        "names": Kind(
            "names",
            gens,
            compose_and_run,
            valid,
            accepted=(CompactHydraException, CommandLineRefused),
            names_file=False,
            timeout_s=120.0,
        )
    }
