"""The task library through the real CLI (``python -m lfd stage=library ...``), as subprocesses.

- ``library.action=activate``, and list showing the active version;
- a read-only library folder (with and without ``-wal``/``-shm`` files beside the
  library): list and show work, delete, activate and learn fail clearly. As root,
  file permissions do not bind, so those runs are made as the user ``nobody``
  (``setpriv``); as any other user, ``chmod`` suffices;
- the README's sweep at small scale: jobs of a ``-m`` sweep learning from two
  different sources store without activating, and ``stage=online`` still runs the
  task that was active before the sweep.
"""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import stat
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from lfd.io.library import TaskLibrary
from lfd.io.recordings import save_recording
from lfd.io.store import RecordingStore
from tests.conftest import REPO

NOBODY = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]


def lfd_cli(args: list[str], home: Path, run_dir: Path, as_nobody: bool = False) -> subprocess.CompletedProcess:
    env = {**os.environ, "LFD_HOME": str(home), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [*(NOBODY if as_nobody else []), sys.executable, "-m", "lfd", *args, f"hydra.run.dir={run_dir}"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env, cwd=REPO)


def _nobody_can_start_lfd() -> None:
    """Skip unless the user ``nobody`` can start this interpreter and import lfd.

    A clone in root's home folder, or in a folder that ``mktemp -d`` made (mode 0700), keeps its
    ``.venv`` from every other user: the runs as ``nobody`` would fail with "No module named lfd"
    for a reason that has nothing to do with the library.
    """
    probe = subprocess.run(
        [*NOBODY, sys.executable, "-c", "import lfd"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd="/",
        env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"},
    )
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["no output"])[-1]
        pytest.skip(
            f"the user nobody cannot start {sys.executable} with lfd ({last}): the clone or its .venv is in a "
            "folder other users cannot enter (e.g. root's home or a mktemp -d folder); these runs need it readable"
        )


def summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


@pytest.fixture
def world(tmp_path) -> Iterator[Path]:
    """A folder every user can enter (pytest's own tmp_path is private to its user)."""
    base = Path(tempfile.mkdtemp(prefix="lfd-ro-", dir="/tmp"))
    base.chmod(0o755)
    yield base
    for p in [base, *base.rglob("*")]:
        if not p.is_symlink():
            p.chmod(p.stat().st_mode | stat.S_IWUSR | stat.S_IXUSR)
    shutil.rmtree(base)


def read_only_folder(world: Path, synth, wal_files: bool) -> tuple[Path, Path, bool]:
    """``home/library.sqlite`` (2 versions) in a folder made read-only; returns (home, runs, as_nobody)."""
    as_nobody = os.geteuid() == 0
    if as_nobody and shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv: a read-only folder cannot be made that binds")
    if as_nobody:
        _nobody_can_start_lfd()
    home, runs = world / "home", world / "runs"
    home.mkdir()
    runs.mkdir()
    runs.chmod(0o777)
    with TaskLibrary(home / "library.sqlite") as lib:
        lib.add(synth.task(seed=0))
        lib.add(synth.task(seed=1))
    if wal_files:  # a writer that died before its checkpoint: its change (version 1 active) is in the -wal only
        code = (
            "import os, sys, sqlite3; c = sqlite3.connect(sys.argv[1], isolation_level=None); "
            "c.execute('PRAGMA wal_autocheckpoint = 0'); "
            'c.execute("UPDATE names SET active_version = 1"); os._exit(0)'
        )
        subprocess.run([sys.executable, "-c", code, str(home / "library.sqlite")], check=True)
        assert {p.name for p in home.iterdir()} == {"library.sqlite", "library.sqlite-wal", "library.sqlite-shm"}
    for p in home.iterdir():
        p.chmod(0o444)
    home.chmod(0o555)
    return home, runs, as_nobody


@pytest.mark.slow
@pytest.mark.parametrize("wal_files", [False, True], ids=["clean", "with -wal and -shm"])
def test_a_read_only_library_folder(world, synth, wal_files):
    home, runs, as_nobody = read_only_folder(world, synth, wal_files)
    before = {p.name: p.read_bytes() for p in home.iterdir()}
    active = 1 if wal_files else 2  # the -wal file's change is seen

    out = lfd_cli(["stage=library"], home, runs / "list", as_nobody)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "(read-only): 2 task version(s)" in out.stdout
    rows = [line.split() for line in out.stdout.splitlines() if line.startswith("assembly ")]
    assert [(r[1], r[-1] == "yes") for r in rows] == [("1", active == 1), ("2", active == 2)]

    out = lfd_cli(["stage=library", "library.action=show", "library.task=assembly"], home, runs / "show", as_nobody)
    assert out.returncode == 0, out.stderr[-2000:]
    assert f"Task 'assembly' version {active} (active)" in out.stdout

    if wal_files:  # the writes below fail the same way with or without them
        assert {p.name: p.read_bytes() for p in home.iterdir()} == before
        return
    for action in (["library.action=delete"], ["library.action=activate", "library.version=1"]):
        out = lfd_cli(["stage=library", *action, "library.task=assembly"], home, runs / action[0][15:], as_nobody)
        assert out.returncode == 2 and "Traceback" not in out.stderr
        assert "is open read-only (the file or its folder is not writable)" in out.stderr
    learn = ["stage=learn", "source=synthetic", "source.n_recordings=3", "source.n_samples=60", "figures=false"]
    out = lfd_cli([*learn, "n_points=50", "dtw=dtaidistance"], home, runs / "learn", as_nobody)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert summary(runs / "learn")["error"].startswith("Cannot store task 'synthetic': the task library")
    assert {p.name: p.read_bytes() for p in home.iterdir()} == before  # nothing changed, nothing added


def test_a_wal_file_that_cannot_be_read_read_only(world, synth):
    home, runs, as_nobody = read_only_folder(world, synth, wal_files=True)
    home.chmod(0o755)
    (home / "library.sqlite-shm").unlink()  # copied without it: SQLite needs to create it, which it cannot
    home.chmod(0o555)
    out = lfd_cli(["stage=library"], home, runs / "list", as_nobody)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "its write-ahead log 'library.sqlite-wal' holds changes that SQLite can only read with write" in out.stderr


@pytest.mark.slow
def test_activate_through_the_cli(tmp_path, synth):
    home = tmp_path / "home"
    with TaskLibrary(home / "library.sqlite") as lib:
        lib.add(synth.task(seed=0))
        lib.add(synth.task(seed=1))
    base = ["stage=library", "library.task=assembly"]
    out = lfd_cli([*base, "library.action=activate", "library.version=1"], home, tmp_path / "a")
    assert out.returncode == 0, out.stderr[-2000:]
    assert "task 'assembly' version 1 is now the active one" in out.stdout
    assert summary(tmp_path / "a")["library"] == {"action": "activate", "task": "assembly", "version": 1}
    out = lfd_cli([*base, "library.action=activate"], home, tmp_path / "b")
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "library.action=activate needs a version: expected library.version=<n>, received none" in out.stderr
    out = lfd_cli([*base, "library.action=activate", "library.version=99999999999999999999999"], home, tmp_path / "c")
    assert out.returncode != 0 and "Traceback" not in out.stderr
    out = lfd_cli([*base, "library.action=delete", "library.version=1"], home, tmp_path / "d")
    assert out.returncode == 0, out.stderr[-2000:]
    assert "version 1 was the active one: matching now uses version 2 (the newest)" in out.stdout
    with TaskLibrary(home / "library.sqlite") as lib:
        assert lib.versions("assembly") == [2] and lib.active_version("assembly") == 2


@pytest.mark.slow
def test_sweep_jobs_never_replace_the_task_that_stage_online_runs(tmp_path, synth):
    """The README's 9-job sweep at small scale: two jobs, two sources (the recordings store and source=synthetic)."""
    home = tmp_path / "home"
    with TaskLibrary(home / "library.sqlite") as lib:
        assert lib.add(synth.task(seed=0)) == 1  # the task a normal run learned: active
    RecordingStore(home / "recordings").append([synth.recording(s) for s in range(3)])
    sweep = [
        "-m",
        "stage=learn",
        "source=mcap,synthetic",  # the store (-> 'assembly') and another source (-> 'synthetic')
        "figures=false",
        "n_points=100",
        "dtw=dtaidistance",
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
    ]
    env = {**os.environ, "LFD_HOME": str(home)}
    out = subprocess.run([sys.executable, "-m", "lfd", *sweep], capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    jobs = {summary(tmp_path / "sweep" / j)["task"]["name"]: summary(tmp_path / "sweep" / j)["task"] for j in "01"}
    assert set(jobs) == {"assembly", "synthetic"}
    assert jobs["assembly"]["version"] == 2 and jobs["assembly"]["activated"] is False
    assert (
        "stored task 'assembly' as version 2 without activating it (a job of a -m sweep): stage=online keeps "
        "using version 1" in out.stdout
    )
    with TaskLibrary(home / "library.sqlite") as lib:
        assert lib.active_version("assembly") == 1 and lib.versions("assembly") == [1, 2]
    scene = tmp_path / "scene.mcap"
    save_recording(synth.recording(99, name="scene"), scene)  # the objects as perceived now
    online = ["stage=online", "scene=files", f"scene.path={scene}", "executor=dryrun", "confirm=yes", "figures=false"]
    out = lfd_cli(online, home, tmp_path / "online")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert (summary(tmp_path / "online")["online"]["task"], summary(tmp_path / "online")["online"]["version"]) == (
        "assembly",
        1,
    )
    conn = sqlite3.connect(home / "library.sqlite")
    assert conn.execute("SELECT name, last_version, active_version FROM names ORDER BY name").fetchall() == [
        ("assembly", 2, 1),
        ("synthetic", 1, None),
    ]
    conn.close()
