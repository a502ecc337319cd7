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


def require_app_and_backends(*dtw_names: str) -> None:
    """Skip, saying what is missing, until the app and the swept backends exist."""
    if importlib.util.find_spec("lfd.app") is None:
        pytest.skip("lfd/app.py (the Hydra entry point, `python -m lfd`) does not exist yet")
    if importlib.util.find_spec("hydra_plugins.hydra_joblib_launcher") is None:
        pytest.skip("hydra-joblib-launcher is not installed (pip install lfd[joblib])")
    missing = sorted(set(dtw_names) - set(lfd.available("dtw")))
    if missing:
        pytest.skip(f"DTW backends {missing} are not registered yet; the sweep needs {list(dtw_names)}")


def test_joblib_sweep_runs_each_job_in_parallel_with_its_own_summary(tmp_path: Path, lfd_home: Path):
    require_app_and_backends("numba", "dtaidistance")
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
        assert summary["arms"]["left"]["reference"] is not None
        overrides = yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text())
        swept |= {o for o in overrides if o.startswith("dtw=")}
    assert swept == {"dtw=numba", "dtw=dtaidistance"}
    # the launcher really was joblib (Hydra records the composed hydra config of each job)
    hydra_cfg = yaml.safe_load((jobs[0] / ".hydra" / "hydra.yaml").read_text())
    assert "JoblibLauncher" in hydra_cfg["hydra"]["launcher"]["_target_"]
