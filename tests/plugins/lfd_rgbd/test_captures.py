"""The two real RGB-D captures of ../shared/data/pcl_tabletop (PCL's test clouds) segmented by perception=rgbd.

Both are organized 640 x 480 binary_compressed PCD files in the camera's optical frame (y down), so the
up direction is given as the camera's -y, with a wide tilt: the floor of the milk scene is seen from
about 35 degrees above. What SOURCE.md measured by hand: the milk scene's support plane with 3 objects
whose tops stand about 0.21, 0.25 and 0.26 m above it (within 1.2 m of the camera); the mug scene's
table with the mug on it, where the wall behind holds more points than the table.
"""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd_rgbd.readers import read_cloud
from tests.conftest import shared_data

pytestmark = pytest.mark.slow  # reading binary_compressed compiles the LZF kernel once (numba), a few seconds

CAMERA_UP = [0.0, -1.0, 0.0]


def _perceive(name: str, workspace=None):
    cloud = read_cloud(shared_data("pcl_tabletop", name))
    assert cloud.shape == (480, 640, 3)
    stage = lfd.create("perception", "rgbd", up=CAMERA_UP, max_tilt_deg=45.0, workspace=workspace)
    return cloud, stage, stage.perceive(cloud)


def test_milk_scene_plane_and_the_three_objects_with_their_heights():
    cloud, stage, seen = _perceive("milk_cartoon_all_small_clorox.pcd", workspace=[[-2, -2, 0], [2, 2, 1.2]])
    finite = np.isfinite(cloud).all(axis=2).mean()
    assert 0.68 < finite < 0.88  # 12-32 % of the pixels have no depth
    plane = stage.plane_
    assert 25 < plane.tilt_deg(np.array(CAMERA_UP)) < 45  # the floor, seen obliquely
    assert plane.n_inliers > 5000
    tops = sorted(round(b.top_m, 2) for b in stage.boxes_)
    assert len(seen) == 3, [(o.name, o.pose[:3], o.size) for o in seen]
    np.testing.assert_allclose(tops, [0.21, 0.25, 0.26], atol=0.015)
    # the milk carton is the box among them; the two bottles have no defined yaw
    yaws = [d["yaw_deg"] is not None for d in stage.detections_]
    assert 1 <= sum(yaws) <= 2
    for obj in seen:
        assert min(obj.size[:2]) > 0.02 and max(obj.size[:2]) < 0.2


def test_mug_scene_table_not_wall_and_the_mug():
    _, stage, seen = _perceive("table_scene_mug_stereo_textured.pcd")
    plane = stage.plane_
    assert plane.tilt_deg(np.array(CAMERA_UP)) < 45
    # the wall faces the camera (normal along the optical axis); the table's normal does not
    assert abs(plane.normal @ [0.0, 0.0, 1.0]) < 0.7
    assert len(seen) == 1
    (mug,) = seen
    assert stage.detections_[0]["yaw_deg"] is None  # a mug is not a box
    assert 0.08 < stage.boxes_[0].top_m < 0.16
    assert min(mug.size[:2]) > 0.06 and max(mug.size[:2]) < 0.16
