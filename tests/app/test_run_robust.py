"""``lfd.app.cli.run`` under bad input and broken parts: a clear error, and ``summary.json`` whatever happens.

In this process, with configs composed by Hydra's compose API (tests/app/test_cli_robust.py runs the
real CLI for a few of the same cases).
"""

from __future__ import annotations

import json
import re
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hydra import compose, initialize_config_module
from hydra.errors import ConfigCompositionException
from omegaconf import DictConfig

from lfd import hookimpl
from lfd.app.cli import EXIT_ERROR, EXIT_INTERNAL, run
from lfd.app.config import register_configs
from lfd.io.mcap import iter_json
from lfd.types import ArmStream, Recording

SMALL = [
    "stage=learn",
    "source=synthetic",
    "source.n_recordings=3",
    "source.n_samples=60",
    "figures=false",
    "n_points=50",
]
K3 = "gmm.n_components=3"


def compose_cfg(home: Path, *overrides: str) -> DictConfig:
    register_configs()
    with initialize_config_module(config_module="lfd.conf", version_base="1.3"):
        return compose(config_name="config", overrides=[f"paths.root={home}", *overrides])


def summary_of(run_dir: Path) -> dict[str, Any]:
    return json.loads((run_dir / "summary.json").read_text())


def test_a_healthy_run_has_an_empty_repairs_key_and_no_warnings(tmp_path):
    assert run(compose_cfg(tmp_path / "home", *SMALL, K3), tmp_path / "run") == 0
    s = summary_of(tmp_path / "run")
    assert s["repairs"] == {} and "warnings" not in s and s["exit_status"] == 0


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("n_points=0", r"The 'n_points' parameter of lfd's config must be an int in \[2, 100000\]\. Got 0 instead\. "),
        ("n_points=-3", r"must be an int in \[2, 100000\]\. Got -3 instead\. Set n_points=<samples"),
        ("n_points=100000000", r"Got 100000000 instead\. Set n_points=<samples of the learned trajectory>"),
        (
            "~gmm",
            r"No gmm implementation is chosen: expected the config group 'gmm' with a name \(one of \[.*'numpy'.*\]\), "
            r"received nothing \(removed with ~gmm\?\)\. Choose one on the command line \(gmm=<name>\)",
        ),
        (
            "paths.recordings=${oc.env:LFD_TEST_SURELY_UNSET}",
            r"The config cannot be resolved at 'paths.recordings': .*Environment variable 'LFD_TEST_SURELY_UNSET' not "
            r"found.*Expected every \$\{\.\.\.\} interpolation to resolve",
        ),
    ],
)
def test_config_errors_are_clear_and_still_write_the_summary(tmp_path, capsys, override, match):
    cfg = compose_cfg(tmp_path / "home", *SMALL, *([] if override == "~gmm" else [K3]), override)
    assert run(cfg, tmp_path / "run") == EXIT_ERROR
    s = summary_of(tmp_path / "run")
    assert s["exit_status"] == 2
    assert re.search(match, s["error"]), s["error"]
    err = capsys.readouterr().err
    assert err.startswith("lfd: error: ") and "Traceback" not in err


def test_the_config_checks_raise_lfd_errors():
    from omegaconf import OmegaConf

    from lfd.app.config import stage_params
    from lfd.app.config_checks import check_options
    from lfd.errors import ParameterError, PluginError

    with pytest.raises(ParameterError, match=r"^The 'n_points' parameter of lfd's config must be an int in \[2, "):
        check_options(OmegaConf.create({"n_points": 1}))
    with pytest.raises(PluginError, match=r"^No dtw implementation is chosen: .* received a dtw without name\. "):
        stage_params(OmegaConf.create({"cost": "squared"}), "dtw")


def test_a_float_n_points_is_refused_by_the_typed_schema(tmp_path):
    with pytest.raises(ConfigCompositionException, match=r"n_points=1e8"):
        compose_cfg(tmp_path, "n_points=1e8")


def _csv(folder: Path, t: np.ndarray, position_scale: float = 1.0, n_files: int = 3) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(n_files):
        lines = ["t,x,y,z,qx,qy,qz,qw"]
        for i, ti in enumerate(t):
            lines.append(f"{float(ti)!r},{position_scale * i / len(t)},{0.1 * k},0.2,0,0,0,1")
        (folder / f"r{k}.csv").write_text("\n".join(lines) + "\n")
    return folder


def test_time_stamps_near_1e300_are_refused_and_the_summary_is_written(tmp_path):
    data = _csv(tmp_path / "data", 1e300 * (1 + np.arange(40) / 40))
    cfg = compose_cfg(tmp_path / "home", "stage=learn", "source=files", f"source.path={data}", "figures=false")
    assert run(cfg, tmp_path / "run") == EXIT_ERROR
    error = summary_of(tmp_path / "run")["error"]
    assert "lasts 9.75e+299 s: expected one demonstration of at most 1e+06 s" in error, error
    assert (tmp_path / "run" / "run.mcap").stat().st_size > 0


def test_the_summary_is_written_when_the_run_log_cannot_be_finished(tmp_path, monkeypatch):
    from lfd.app.runlog.log import RunLog

    def broken_close(self):
        raise struct.error("argument out of range")  # what a time stamp of 1e300 s did to the MCAP writer

    monkeypatch.setattr(RunLog, "close", broken_close)
    assert run(compose_cfg(tmp_path / "home", *SMALL, K3), tmp_path / "run") == 0
    s = summary_of(tmp_path / "run")
    assert s["exit_status"] == 0 and s["arms"]["left"]["n_components"] == 3
    assert any("could not be finished and may be incomplete: error: argument out of range" in w for w in s["warnings"])


def test_a_raising_third_party_observer_does_not_break_the_run(tmp_path):
    from lfd.plugins import get_plugin_manager

    class Broken:
        @hookimpl
        def lfd_step_end(self, step, inputs, outputs):
            raise RuntimeError("dashboard offline")

    pm = get_plugin_manager()
    pm.register(Broken(), name="lfd_dashboard")
    try:
        assert run(compose_cfg(tmp_path / "home", *SMALL, K3), tmp_path / "run") == 0
    finally:
        pm.unregister(name="lfd_dashboard")
    s = summary_of(tmp_path / "run")
    assert s["seconds"]["load"] >= 0 and "gmm" in s["arms"]["left"]["seconds"]  # lfd's own observer kept working
    assert any(
        "observer 'lfd_dashboard' failed in lfd_step_end" in w and "RuntimeError: dashboard offline" in w
        for w in s["warnings"]
    )
    logs = [m["message"] for _, _, m in iter_json(tmp_path / "run" / "run.mcap", ["/lfd/log"])]
    assert any("observer 'lfd_dashboard' failed" in m for m in logs)  # and in the run log


def test_an_internal_error_is_said_with_exit_status_1_and_the_summary_written(tmp_path, monkeypatch, capsys):
    import lfd.app.perform

    monkeypatch.setattr(lfd.app.perform, "perform", lambda run: {}["no such key"])
    assert run(compose_cfg(tmp_path / "home", *SMALL, K3), tmp_path / "run") == EXIT_INTERNAL
    assert summary_of(tmp_path / "run")["error"] == "internal error: KeyError: 'no such key'"
    err = capsys.readouterr().err
    assert err.startswith("lfd: internal error: KeyError: 'no such key'\nThis is a bug in lfd, not in your input")
    assert "Traceback" not in err


def test_a_run_directory_below_a_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert run(compose_cfg(tmp_path / "home", *SMALL, K3), tmp_path / "file" / "run") == EXIT_ERROR
    assert "lfd: error: Cannot create the run directory" in capsys.readouterr().err


def _flipping_recordings(n: int = 3, samples: int = 60) -> list[Recording]:
    """Recordings whose quaternion sign flips half way (q and -q: the same rotation), slightly off unit norm."""
    rng = np.random.default_rng(1)
    out = []
    for k in range(n):
        s = np.linspace(0, 1, samples)
        q = np.column_stack([0 * s, 0 * s, np.sin(0.3 * s), np.cos(0.3 * s)]) * 1.01  # renormalised by lfd
        q[samples // 2 :] *= -1
        position = np.column_stack([s, 0.1 * k + 0.002 * rng.normal(size=samples), 0.2 + 0 * s])
        stream = ArmStream(t=2 * s, pose=np.hstack([position, q]), gripper=np.zeros(samples, bool))
        out.append(Recording({"left": stream}, name=f"flip-{k}"))
    return out


def test_repairs_are_counted_in_the_summary_and_logged_in_the_run_log(tmp_path, capsys):
    from lfd.io.store import RecordingStore

    home = tmp_path / "home"
    RecordingStore(home / "recordings").append(_flipping_recordings())
    cfg = compose_cfg(home, "stage=learn", "gmm.n_components=3", "figures=false", "n_points=50")
    assert run(cfg, tmp_path / "run") == 0
    s = summary_of(tmp_path / "run")
    assert s["repairs"] == {"quaternion_sign_flips": 90, "quaternions_renormalised": 180}
    assert "  repaired: 90 quaternion sign flips, 180 quaternions renormalised" in capsys.readouterr().out
    log = tmp_path / "run" / "run.mcap"
    messages = [m["message"] for _, _, m in iter_json(log, ["/lfd/log"])]
    assert "repaired arm 'left': 90 quaternion sign flips" in messages
    assert [m for _, _, m in iter_json(log, ["/lfd/repairs"])] == [s["repairs"]]
