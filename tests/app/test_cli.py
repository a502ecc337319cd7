"""The real Hydra CLI, run as a subprocess from a directory outside the repository."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import shared_data

FAST = ["figures=false", "n_points=100"]


def lfd_cli(
    args: list[str], cwd: Path, home: Path, check: bool = True, timeout: float = 300, env: dict | None = None
) -> subprocess.CompletedProcess:
    full_env = {**os.environ, "LFD_HOME": str(home), **(env or {})}
    proc = subprocess.run(
        [sys.executable, "-m", "lfd", *args],
        cwd=cwd,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"lfd {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


def summary_of(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


def test_help_lists_every_group_and_option(tmp_path):
    out = lfd_cli(["--help"], tmp_path, tmp_path / "home").stdout
    for group, option in [
        ("source", "sim"),
        ("source", "files"),
        ("dtw", "numba"),
        ("dtw", "dtaidistance"),
        ("dtw", "tslearn"),
        ("gmm", "sklearn"),
        ("gmm", "numpy"),
        ("selector", "paper"),
        ("segmenter", "gripper"),
        ("executor", "pybullet"),
        ("executor", "dryrun"),
        ("compute", "local"),
    ]:
        assert group in out and option in out, (group, option)


def test_unknown_option_lists_available(tmp_path):
    proc = lfd_cli(["dtw=nope"], tmp_path, tmp_path / "home", check=False)
    assert proc.returncode != 0
    assert "Could not find 'dtw/nope'" in proc.stderr
    assert "numba" in proc.stderr and "dtaidistance" in proc.stderr


def test_wrong_type_is_refused_by_the_schema(tmp_path):
    proc = lfd_cli(["seed=abc"], tmp_path, tmp_path / "home", check=False)
    assert proc.returncode != 0
    assert "seed" in proc.stderr and "abc" in proc.stderr


def test_unknown_stage_is_refused(tmp_path):
    proc = lfd_cli(["stage=fly"], tmp_path, tmp_path / "home", check=False)
    assert proc.returncode != 0
    assert "fly" in proc.stderr and "acquire" in proc.stderr


def test_wrong_stage_parameter_is_a_clean_error(tmp_path):
    proc = lfd_cli(
        ["stage=learn", "source=synthetic", "+selector.dimz=3", *FAST, f"hydra.run.dir={tmp_path / 'run'}"],
        tmp_path,
        tmp_path / "home",
        check=False,
    )
    assert proc.returncode == 2
    assert "Unknown parameter(s) ['dimz'] for selector=paper" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_learn_on_real_pouring_recordings(tmp_path):
    data = shared_data("robottasks9", "pouring.npy")
    run_dir = tmp_path / "run"
    lfd_cli(
        ["stage=learn", "source=files", f"source.path={data}", f"hydra.run.dir={run_dir}", "n_points=200"],
        tmp_path,
        tmp_path / "home",
    )
    s = summary_of(run_dir)
    left = s["arms"]["left"]
    assert len(left["similarity"]) == 9
    assert left["reference"] == int(min(range(9), key=lambda i: left["similarity"][i]))
    assert left["partner"] != left["reference"]
    assert left["rmse_position_m"] < 0.05 and left["rmse_orientation_deg"] < 20
    assert s["task"]["stored"] is False  # no gripper channel: learning runs on what there is
    assert (run_dir / "run.mcap").stat().st_size > 0
    assert (run_dir / ".hydra" / "config.yaml").exists()
    for name in [
        "fig3_left_demonstrations.png",
        "fig4_left_alignment.png",
        "fig5_left_x_gmm_gmr.png",
        "fig6_left_y_gmm_gmr.png",
        "fig7_left_z_gmm_gmr.png",
    ]:
        assert (run_dir / name).stat().st_size > 1000, name


def test_acquire_needs_a_live_source(tmp_path):
    proc = lfd_cli(
        ["stage=acquire", "source=synthetic", f"hydra.run.dir={tmp_path / 'run'}"],
        tmp_path,
        tmp_path / "home",
        check=False,
    )
    assert proc.returncode == 2
    assert "stage=acquire records new demonstrations, which needs a live source" in proc.stderr


@pytest.mark.slow
def test_sweep_gives_each_job_its_directory(tmp_path):
    sweep = tmp_path / "sweep"
    lfd_cli(
        [
            "-m",
            "stage=learn",
            "source=synthetic",
            "dtw=numba,dtaidistance",
            "gmm.n_components=3,4",
            *FAST,
            f"hydra.sweep.dir={sweep}",
        ],
        tmp_path,
        tmp_path / "home",
    )
    summaries = [summary_of(sweep / str(i)) for i in range(4)]
    assert sorted(s["arms"]["left"]["n_components"] for s in summaries) == [3, 3, 4, 4]
    # the DTW backends agree, so the selection does too
    assert len({(s["arms"]["left"]["reference"], s["arms"]["left"]["partner"]) for s in summaries}) == 1


def test_third_party_plugin_adds_backend_and_option(tmp_path):
    pytest.importorskip("lfd_banded_dtw", reason="install ./plugins/third_party_example to test it")
    run_dir = tmp_path / "run"
    lfd_cli(
        ["stage=learn", "source=synthetic", "source.n_samples=80", "dtw=banded", *FAST, f"hydra.run.dir={run_dir}"],
        tmp_path,
        tmp_path / "home",
    )
    cfg = (run_dir / ".hydra" / "config.yaml").read_text()
    assert "name: banded" in cfg and "window: null" in cfg
    assert summary_of(run_dir)["arms"]["left"]["n_components"] >= 1
