"""summary.json and sweep.json are strict JSON: a NaN or an infinity is written as null (lfd/io/jsonable.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from omegaconf import OmegaConf

from lfd.app.summary import RunSummary
from lfd.app.sweep import LfdCallback


def strict_loads(text: str) -> Any:
    """``json.loads`` that refuses ``NaN``, ``Infinity`` and ``-Infinity`` (Python writes them; JSON has none)."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"non-JSON constant {constant!r}")

    return json.loads(text, parse_constant=refuse)


def test_a_summary_with_nan_reads_back_as_strict_json_with_null(tmp_path: Path):
    summary = RunSummary(stage="learn", paths={"run_dir": str(tmp_path)})
    summary.arms = {
        "left": {
            "rmse_position_m": float("nan"),
            "log_likelihood": np.float64("-inf"),
            "similarity": np.array([1.0, np.nan]),
            "n_components": np.int64(6),
        }
    }
    summary.online = {"score": np.float32("inf"), "checks": {"no_collision": np.bool_(True)}}
    summary.write(tmp_path / "summary.json")
    back = strict_loads((tmp_path / "summary.json").read_text())
    left = back["arms"]["left"]
    assert left["rmse_position_m"] is None and left["log_likelihood"] is None
    assert left["similarity"] == [1.0, None] and left["n_components"] == 6
    assert back["online"] == {"score": None, "checks": {"no_collision": True}}


def test_the_strict_reader_would_catch_python_s_nan():
    with pytest.raises(AssertionError, match="non-JSON constant 'NaN'"):
        strict_loads(json.dumps({"rmse_position_m": float("nan")}))


def test_sweep_json_is_strict_when_a_job_s_summary_held_nan(tmp_path: Path, capsys):
    job = tmp_path / "0"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "overrides.yaml").write_text("- dtw=numba\n")
    # an older lfd wrote NaN into summary.json (Python's json reads it back as a float NaN)
    (job / "summary.json").write_text('{"exit_status": 0, "arms": {"left": {"rmse_orientation_deg": NaN}}}')
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path)}, "run": {"dir": str(tmp_path / "r")}}})
    LfdCallback().on_multirun_end(config)
    (row,) = strict_loads((tmp_path / "sweep.json").read_text())
    assert row["rmse"] == {"left": {"position_mm": None, "orientation_deg": None}}
    assert "  0    0     - mm - deg" in capsys.readouterr().out  # not measured: a dash, not a crash of the table
