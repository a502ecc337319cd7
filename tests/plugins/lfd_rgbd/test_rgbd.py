"""perception=rgbd on synthetic tabletop clouds: plane, clusters, yaw-only boxes, names, bad inputs."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import DataError, ParameterError
from tests.plugins.lfd_rgbd.clouds import BOXES, TABLE_Z, tabletop

WORKSPACE = [[0.25, -0.75, 0.6], [1.2, 0.75, 1.3]]
CELL = {name: {"position": [x, y], "size": [sx, sy, sz]} for name, x, y, _, sx, sy, sz in BOXES}


def rgbd(**params):
    return lfd.create("perception", "rgbd", **{"workspace": WORKSPACE, "objects": CELL, **params})


def _yaw_error(a: float, b: float, symmetry: float = 90.0) -> float:
    d = (a - b) % symmetry
    return min(d, symmetry - d)


def test_boxes_found_with_their_pose_size_and_the_cell_names():
    stage = rgbd()
    seen = stage.perceive(tabletop(noise_m=0.0015, nan_fraction=0.2, seed=1))
    assert [o.name for o in seen] == ["A", "B", "C"]
    assert stage.plane_.tilt_deg(np.array([0, 0, 1.0])) < 0.5
    assert abs(-stage.plane_.offset - TABLE_Z) < 0.001
    for obj, det, (_, x, y, yaw, sx, sy, sz) in zip(seen, stage.detections_, BOXES):
        assert np.linalg.norm(obj.pose[:3] - [x, y, TABLE_Z + sz / 2]) < 0.002
        assert _yaw_error(det["yaw_deg"], yaw) < 1.5
        np.testing.assert_allclose(np.sort(obj.size[:2]), np.sort([sx, sy]), atol=0.002)
        assert obj.size[2] == pytest.approx(sz, abs=0.001)
        assert abs(np.linalg.norm(obj.pose[3:]) - 1) < 1e-9


def test_rectangular_box_keeps_its_long_side_with_its_yaw():
    boxes = (("R", 0.7, 0.1, 25.0, 0.16, 0.06, 0.05),)
    stage = rgbd(objects=None)
    (obj,) = stage.perceive(tabletop(boxes, noise_m=0.001))
    x_axis = lfd.quaternion.rotate(obj.pose[3:], [1.0, 0.0, 0.0])
    long_axis = x_axis if obj.size[0] > obj.size[1] else lfd.quaternion.rotate(obj.pose[3:], [0.0, 1.0, 0.0])
    angle = np.degrees(np.arctan2(long_axis[1], long_axis[0]))
    assert _yaw_error(angle, 25.0, 180.0) < 1.5
    np.testing.assert_allclose(np.sort(obj.size), [0.05, 0.06, 0.16], atol=0.002)


def test_names_without_known_objects_go_by_position_and_stay_across_frames():
    stage = rgbd(objects=None)
    first = stage.perceive(tabletop(seed=0))
    # ordered by x, then y: A (0.65, 0.30) and B (0.65, -0.30) before C (0.75, 0)
    by_name = {o.name: o.pose[:2] for o in first}
    assert sorted(by_name) == ["object_1", "object_2", "object_3"]
    np.testing.assert_allclose(by_name["object_1"], [0.65, -0.30], atol=0.003)
    np.testing.assert_allclose(by_name["object_3"], [0.75, 0.0], atol=0.003)
    moved = tuple((n, x + 0.02, y - 0.01, yaw + 5, sx, sy, sz) for n, x, y, yaw, sx, sy, sz in BOXES)
    again = {o.name: o.pose[:2] for o in stage.perceive(tabletop(moved, seed=1))}
    for name in by_name:
        np.testing.assert_allclose(again[name], by_name[name] + [0.02, -0.01], atol=0.003)
    # a new object gets the next free name; the known ones keep theirs
    extra = (*moved, ("D", 0.95, 0.4, 0.0, 0.05, 0.05, 0.1))
    names = {o.name for o in stage.perceive(tabletop(extra, seed=2))}
    assert names == {"object_1", "object_2", "object_3", "object_4"}


def test_a_round_object_has_no_yaw():
    pts = tabletop(BOXES[:1], noise_m=0.001)
    x, y = pts[:, 0], pts[:, 1]
    mug = np.hypot(x - 0.8, y + 0.2) < 0.04
    pts[mug, 2] = TABLE_Z + 0.1
    stage = rgbd(objects=None)
    stage.perceive(pts)
    by_size = sorted(stage.detections_, key=lambda d: d["size"][2])
    assert by_size[0]["yaw_deg"] is not None  # the box
    assert by_size[1]["yaw_deg"] is None  # the cylinder
    np.testing.assert_allclose(by_size[1]["size"], [0.08, 0.08, 0.1], atol=0.004)


def test_the_supporting_plane_is_found_when_a_wall_holds_more_points():
    pts = tabletop(noise_m=0.001)
    y, z = np.meshgrid(np.arange(-0.7, 0.7, 0.002), np.arange(0.76, 1.3, 0.002))
    wall = np.column_stack([np.full(y.size, 1.15), y.ravel(), z.ravel()])
    assert len(wall) > len(pts)
    stage = rgbd()
    seen = stage.perceive(np.vstack([pts, wall]))
    assert stage.plane_.tilt_deg(np.array([0, 0, 1.0])) < 1.0
    assert [o.name for o in seen][:3] == ["A", "B", "C"]


def test_a_lid_lying_apart_from_its_box_joins_it():
    pts = tabletop(BOXES[2:], noise_m=0.0)
    lid = (np.abs(pts[:, 0] - 0.75) < 0.02) & (np.abs(pts[:, 1]) < 0.02)
    pts[lid, 2] = TABLE_Z + 0.06 + 0.03  # a knob 3 cm above the top: a cluster of its own
    stage = rgbd(objects=None, cluster_tolerance_m=0.01)
    assert len(stage.perceive(pts)) == 1


def test_nan_cloud_is_refused():
    with pytest.raises(DataError, match="finite point"):
        rgbd().perceive(np.full((480, 640, 3), np.nan))


def test_millimetres_are_refused_with_the_fix():
    with pytest.raises(DataError, match="millimetres"):
        rgbd(workspace=None).perceive(tabletop() * 1000.0)


def test_no_plane_is_refused():
    y, z = np.meshgrid(np.arange(-0.5, 0.5, 0.005), np.arange(0.7, 1.2, 0.005))
    wall = np.column_stack([np.full(y.size, 1.0), y.ravel(), z.ravel()])
    with pytest.raises(DataError, match="No supporting plane found"):
        rgbd().perceive(wall)


def test_an_empty_table_is_refused():
    with pytest.raises(DataError, match="No object found on the plane"):
        rgbd().perceive(tabletop(()))


def test_objects_under_the_table_name_the_calibration():
    pts = tabletop()
    pts[:, 2] = 2 * TABLE_Z - pts[:, 2]  # a mirrored extrinsic: the boxes hang under the table top
    with pytest.raises(DataError, match="extrinsic calibration"):
        rgbd().perceive(pts)


def test_more_objects_than_allowed_are_refused():
    with pytest.raises(DataError, match=r"perception\.max_objects=2"):
        rgbd(max_objects=2).perceive(tabletop())


def test_a_workspace_without_points_is_refused():
    with pytest.raises(DataError, match=r"No point of the cloud lies in perception\.workspace"):
        rgbd(workspace=[[5, 5, 5], [6, 6, 6]]).perceive(tabletop())


def test_no_cloud_is_refused():
    with pytest.raises(DataError, match="needs a point cloud"):
        rgbd().perceive(None)
    with pytest.raises(DataError, match=r"\(N, 3\) or \(H, W, 3\)"):
        rgbd().perceive(np.zeros((10, 2)))


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"up": [0, 0, 0]}, "'up' parameter of RgbdPerception must be 3 finite numbers"),
        ({"workspace": [[1, 1, 1], [0, 0, 0]]}, "'workspace' parameter of RgbdPerception"),
        ({"min_height_m": 0.3, "max_height_m": 0.2}, "'min_height_m' parameter of RgbdPerception must be below"),
        ({"max_tilt_deg": 95.0}, "max_tilt_deg"),
    ],
)
def test_bad_parameters_are_refused(params, match):
    with pytest.raises(ParameterError, match=match):
        lfd.create("perception", "rgbd", **params)


def test_truth_gives_the_truth_and_refuses_a_cloud_alone():
    truth = lfd.create("perception", "truth")
    assert not truth.needs_cloud
    objs = (lfd.types.ObjectObservation("A", [0.6, 0.3, 0.78, 0, 0, 0, 1], [0.06, 0.06, 0.06]),)
    assert truth.perceive(None, truth=objs) == objs
    assert truth.detections_[0]["name"] == "A"
    with pytest.raises(DataError, match="perception=truth has no truth to give"):
        truth.perceive(tabletop())
