"""Sweeps run in parallel through Hydra's joblib launcher: the real CLI, as a subprocess."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import lfd

pytestmark = pytest.mark.slow


def require_joblib() -> None:
    """Skip, saying what to install, where the joblib launcher (an extra) is missing."""
    if importlib.util.find_spec("hydra_plugins.hydra_joblib_launcher") is None:
        pytest.skip("hydra-joblib-launcher is not installed (pip install lfd[joblib])")


def test_joblib_sweep_runs_each_job_in_parallel_with_its_own_summary(tmp_path: Path, lfd_home: Path):
    require_joblib()
    assert {"numba", "dtaidistance"} <= set(lfd.available("dtw"))  # built-in plugins: always registered
    sweep_dir = tmp_path / "sweep"
    cmd = [
        sys.executable,
        "-m",
        "lfd",
        "-m",
        "stage=learn",
        "source=synthetic",
        "dtw=numba,dtaidistance",
        "figures=false",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={sweep_dir}",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    jobs = sorted(p for p in sweep_dir.iterdir() if p.is_dir() and p.name.isdigit())
    assert [p.name for p in jobs] == ["0", "1"]
    swept = set()
    for job in jobs:
        summary = json.loads((job / "summary.json").read_text())
        assert summary["exit_status"] == 0, summary.get("error")
        left = summary["arms"]["left"]
        assert left["reference"] in range(len(summary["recordings"])) and left["partner"] != left["reference"]
        overrides = yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text())
        swept |= {o for o in overrides if o.startswith("dtw=")}
    assert swept == {"dtw=numba", "dtw=dtaidistance"}
    text = (sweep_dir / "sweep.json").read_text()
    rows = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in sweep.json"))
    assert [(r["job"], r["exit_status"]) for r in rows] == [("0", 0), ("1", 0)]  # strict JSON, one row per job
    # the launcher really was joblib (Hydra records the composed hydra config of each job)
    hydra_cfg = yaml.safe_load((jobs[0] / ".hydra" / "hydra.yaml").read_text())
    assert "JoblibLauncher" in hydra_cfg["hydra"]["launcher"]["_target_"]
