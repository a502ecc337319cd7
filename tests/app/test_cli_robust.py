"""The real CLI (a subprocess) under broken plugins, bad config, a failing sweep job; its console and lfd.log.

The in-process variants of these cases are in tests/app/test_run_robust.py.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.app.test_cli import lfd_cli, summary_of
from tests.app.test_run_robust import _flipping_recordings

SMALL = ["source=synthetic", "source.n_recordings=3", "source.n_samples=60", "figures=false", "n_points=50"]


def broken_plugins(site: Path) -> Path:
    """A distribution on ``site`` with two broken ``lfd`` plugins: one exits at import, one takes ``dtw=numba``."""
    dist = site / "broken_lfd_plugins-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-lfd-plugins\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[lfd]\nexits = lfd_exits_at_import\ntakes = lfd_takes_numba\n")
    (site / "lfd_exits_at_import.py").write_text("raise SystemExit('usage: mine [-h]')\n")
    (site / "lfd_takes_numba.py").write_text(
        "import lfd\nfrom lfd.stages import DTW\n\n\nclass Mine(DTW):\n    pass\n\n\n"
        "@lfd.hookimpl\ndef lfd_register(registry):\n    registry.add('dtw', 'numba', Mine)\n"
    )
    return site


def test_broken_plugins_take_down_neither_help_nor_the_api(tmp_path):
    site = broken_plugins(tmp_path / "site")
    env = {"PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    proc = lfd_cli(["--help"], tmp_path, tmp_path / "home", env=env)
    assert "dtw: " in proc.stdout and "numba" in proc.stdout
    assert "lfd plugin 'exits' (lfd_exits_at_import) failed to load and is skipped: SystemExit: usage: mine [-h]" in (
        proc.stderr
    )
    assert "lfd plugin 'takes' failed to register and is skipped: PluginError: Two plugins register dtw=numba" in (
        proc.stderr
    )
    api = subprocess.run(
        [sys.executable, "-c", "import lfd; print(lfd.available('dtw'), type(lfd.create('dtw', 'numba')).__name__)"],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        cwd=tmp_path,
        timeout=120,
    )
    assert api.returncode == 0, api.stderr
    assert "'numba'" in api.stdout and "NumbaDTW" in api.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["~gmm"], "lfd: error: No gmm implementation is chosen: expected the config group 'gmm' with a name"),
        (["paths.root=${oc.env:LFD_TEST_SURELY_UNSET}"], "lfd: error: The config cannot be resolved at 'paths.root'"),
        (["hydra.run.dir={tmp}/a_file/run"], "lfd: error: Cannot create the output folder '{tmp}/a_file/run'"),
        (
            ["dtw=0"],
            "cannot be composed into a config: ValueError: Config group override must be a string or a list. Got "
            "int. Expected overrides group=option (an option's name, e.g. dtw=numba) or key=value",
        ),
        (["dtw=[1,2"], "no viable alternative at input '[1,2'"),  # Hydra's own parse error, its own words
    ],
)
def test_config_errors_are_clear_without_a_traceback(tmp_path, args, message):
    (tmp_path / "a_file").write_text("")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    run_dir = [] if any(a.startswith("hydra.run.dir") for a in args) else [f"hydra.run.dir={tmp_path / 'run'}"]
    proc = lfd_cli(["stage=learn", *SMALL, *args, *run_dir], tmp_path, tmp_path / "home", check=False)
    assert proc.returncode == 2, proc.stderr
    assert message.replace("{tmp}", str(tmp_path)) in proc.stderr
    assert "Traceback" not in proc.stderr and "HYDRA_FULL_ERROR" not in proc.stderr


def test_a_sweep_with_a_failing_job_exits_non_zero_and_tabulates_its_jobs(tmp_path):
    sweep = tmp_path / "sweep"
    proc = lfd_cli(
        ["-m", "stage=learn", *SMALL, "dtw=dtaidistance", "gmm.n_components=3", "n_points=50,0"]
        + [f"hydra.sweep.dir={sweep}"],
        tmp_path,
        tmp_path / "home",
        check=False,
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    table = proc.stdout[proc.stdout.index("lfd sweep: 2 job(s)") :].splitlines()
    assert table[0] == f"lfd sweep: 2 job(s) in {sweep}, 1 failed"
    assert table[1].startswith("  every job: stage=learn source=synthetic")
    assert table[2].split() == ["job", "exit", "left", "RMSE", "task", "overrides"]
    assert re.fullmatch(r"  0 +0 +\d+\.\d mm \d+\.\d\d deg +v1 +n_points=50", table[3]), table[3]
    assert table[4].split() == ["1", "2", "-", "-", "n_points=0"]
    assert table[5].startswith("      error: The 'n_points' parameter of lfd's config must be an int in [2, 100000]")
    rows = json.loads((sweep / "sweep.json").read_text())
    assert [(r["job"], r["exit_status"], r.get("task_version")) for r in rows] == [("0", 0, 1), ("1", 2, None)]
    assert rows[0]["rmse"]["left"]["position_mm"] > 0
    # dtaidistance's INFO lines went to the job's lfd.log, not to the console
    assert "be.kuleuven.dtai.distance" not in proc.stdout + proc.stderr
    log = (sweep / "0" / "lfd.log").read_text()
    assert "[be.kuleuven.dtai.distance][INFO] - Computing distances" in log
    assert "[lfd.steps][DEBUG] - distances (arm=left) finished in" in log


def test_repairs_reach_the_console_unless_quiet(tmp_path):
    from lfd.io.store import RecordingStore

    home = tmp_path / "home"
    RecordingStore(home / "recordings").append(_flipping_recordings())
    args = ["stage=learn", "gmm.n_components=3", "figures=false", "n_points=50"]
    loud = lfd_cli([*args, f"hydra.run.dir={tmp_path / 'loud'}"], tmp_path, home)
    assert "lfd: repaired arm 'left': 90 quaternion sign flips\n" in loud.stderr
    quiet = lfd_cli(["-q", *args, f"hydra.run.dir={tmp_path / 'quiet'}"], tmp_path, home)
    assert quiet.stderr == "" and "repaired: 90 quaternion sign flips" in quiet.stdout  # the report stays
    assert summary_of(tmp_path / "quiet")["repairs"]["quaternion_sign_flips"] == 90
    assert "[lfd.repairs][INFO] - repaired arm 'left': 90 quaternion sign flips" in (
        (tmp_path / "quiet" / "lfd.log").read_text()
    )
