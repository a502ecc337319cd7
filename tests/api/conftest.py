"""A folder of demonstrations as a notebook user has one: CSV files and the objects the camera saw."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import lfd


def write_demos(folder: Path, n_recordings: int = 5, arms: tuple[str, ...] = ("left",), seed: int = 0) -> Path:
    """``folder`` with one CSV per (synthetic, seeded) demonstration and arm, and ``objects.json`` beside them.

    One arm: ``demo<i>.csv`` (t, x, y, z, qx, qy, qz, qw, gripper); two: the long format with an ``arm`` column.
    """
    params = {"n_recordings": n_recordings, "n_samples": 150, "n_outliers": 0, "arms": list(arms)}
    recordings = lfd.create("source", "synthetic", **params).load(seed=seed)
    folder.mkdir(parents=True, exist_ok=True)
    for i, recording in enumerate(recordings):
        lines = ["t,x,y,z,qx,qy,qz,qw,gripper" + (",arm" if len(arms) > 1 else "")]
        for arm in arms:
            s = recording.arms[arm]
            for row in np.column_stack([s.t, s.pose, s.gripper.astype(int)]):
                cells = [f"{v:.9g}" for v in row[:-1]] + [str(int(row[-1]))]
                lines.append(",".join(cells + ([arm] if len(arms) > 1 else [])))
        (folder / f"demo{i}.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in recordings[0].objects]
    (folder / "objects.json").write_text(json.dumps({"objects": objects}), encoding="utf-8")
    return folder


@pytest.fixture
def demos(tmp_path: Path) -> Path:
    """Five one-arm demonstrations in a folder whose name has a space (quoted into Hydra's override)."""
    return write_demos(tmp_path / "my demos")
