"""``python -m lfd stage=online scene=cloud scene.path=<file> perception=rgbd`` through the real CLI."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.geometry import look_at
from tests.app.test_cli import lfd_cli, summary_of
from tests.io.helpers import foxglove_problems
from tests.plugins.lfd_rgbd.clouds import BOXES, write_pcd, write_ply

pytestmark = pytest.mark.slow  # a subprocess each


def _camera_view(world: np.ndarray) -> np.ndarray:
    """The cloud in the optical frame of the configured camera (conf/config.yaml's camera.position, target)."""
    pose = look_at([0.62, 0.0, 1.85], [0.72, 0.0, 0.75])
    return (world - pose[:3, 3]) @ pose[:3, :3]


def test_online_phase_on_a_point_cloud_file(tmp_path, assembly_home):
    from tests.plugins.lfd_rgbd.clouds import tabletop

    straight = tuple((n, x, y, 0.0, sx, sy, sz) for n, x, y, _, sx, sy, sz in BOXES)
    path = write_pcd(tmp_path / "view.pcd", _camera_view(tabletop(straight, seed=3)), "binary")
    run = tmp_path / "run"
    args = ["stage=online", "executor=dryrun", "perception=rgbd", "scene=cloud", f"scene.path={path}"]
    lfd_cli([*args, f"hydra.run.dir={run}"], tmp_path, assembly_home)
    online = summary_of(run)["online"]
    assert online["task"] == "assembly" and online["success"]
    assert [p["name"] for p in online["perceived"]] == ["A", "B", "C"]
    for seen, (_, x, y, _, sx, sy, sz) in zip(online["perceived"], straight):
        np.testing.assert_allclose(seen["position"], [x, y, 0.75 + sz / 2], atol=0.003)
        np.testing.assert_allclose(seen["size"], [sx, sy, sz], atol=0.003)
    assert "perception" not in online  # no truth behind a file
    seen_schemas, problems = foxglove_problems(run / "run.mcap")
    assert "foxglove.PointCloud" in seen_schemas and problems == []


def test_a_cloud_of_nans_is_a_user_error(tmp_path, assembly_home):
    path = write_ply(tmp_path / "dark.ply", np.full((100, 3), np.nan))
    args = ["stage=online", "executor=dryrun", "perception=rgbd", "scene=cloud", f"scene.path={path}"]
    proc = lfd_cli([*args, f"hydra.run.dir={tmp_path / 'run'}"], tmp_path, assembly_home, check=False)
    assert proc.returncode == 2, proc.stderr
    assert "The point cloud has 0 finite point(s) of 100" in proc.stderr and "Traceback" not in proc.stderr
