"""Point-cloud files (PCD ascii/binary/binary_compressed, PLY ascii/binary) and scene=cloud."""

from __future__ import annotations

import struct

import numpy as np
import pytest

import lfd
from lfd.errors import DataError, ParameterError
from lfd.geometry import look_at
from lfd_rgbd.readers import lzf_decompress, read_cloud
from tests.plugins.lfd_rgbd.clouds import tabletop, write_pcd, write_ply

RNG = np.random.default_rng(0)
POINTS = RNG.normal(size=(12, 3))
POINTS[3] = np.nan


@pytest.mark.parametrize("fmt", ["ascii", "binary", "binary_compressed"])
def test_pcd_formats_round_trip(tmp_path, fmt):
    got = read_cloud(write_pcd(tmp_path / "c.pcd", POINTS, fmt))
    np.testing.assert_allclose(got, POINTS.astype(np.float32), rtol=1e-6, equal_nan=True)


def test_organized_pcd_keeps_its_image_shape(tmp_path):
    got = read_cloud(write_pcd(tmp_path / "c.pcd", POINTS, "binary_compressed", organized=(4, 3)))
    assert got.shape == (3, 4, 3)
    np.testing.assert_allclose(got.reshape(-1, 3), POINTS.astype(np.float32), rtol=1e-6, equal_nan=True)


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_formats_round_trip(tmp_path, fmt):
    pts = np.nan_to_num(POINTS)
    np.testing.assert_allclose(read_cloud(write_ply(tmp_path / "c.ply", pts, fmt)), pts.astype(np.float32), rtol=1e-6)


def test_lzf_back_references_overlap_their_output():
    # "abc" as a literal run, then a 6-byte back reference at distance 3: "abcabcabc"
    assert lzf_decompress(bytes([2]) + b"abc" + bytes([4 << 5, 2]), 9) == b"abcabcabc"
    # a long back reference (length byte): 2 literals then 7 + 3 + 2 = 12 copies of "xy"
    assert lzf_decompress(bytes([1]) + b"xy" + bytes([7 << 5, 3, 1]), 14) == b"xy" * 7


def test_damaged_lzf_is_a_data_error():
    with pytest.raises(DataError, match="LZF data of a binary_compressed PCD is damaged"):
        lzf_decompress(bytes([4 << 5, 200]), 9)  # a reference before the start


@pytest.mark.parametrize(
    ("content", "name", "match"),
    [
        (b"VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n", "a.pcd", "no x, y, z fields"),
        (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n", "b.pcd", "no complete header"),
        (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 9\nDATA binary\n\0\0", "c.pcd", "cut short"),
        (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA zip\n", "d.pcd", "expected ascii, binary"),
        (b"FIELDS x y z\nWIDTH 1\nDATA ascii\n", "e.pcd", "damaged PCD header"),
        (b"not a ply\n", "f.ply", "not a PLY file"),
        (b"ply\nformat ascii 1.0\nelement face 1\nend_header\n", "g.ply", "no vertex element"),
        (b"x", "h.xyz", "expected a .pcd or .ply file"),
    ],
)
def test_bad_files_are_data_errors_naming_them(tmp_path, content, name, match):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(DataError, match=match):
        read_cloud(path)


def test_a_missing_file_is_a_data_error(tmp_path):
    with pytest.raises(DataError, match="No point-cloud file at"):
        read_cloud(tmp_path / "none.pcd")


def test_binary_compressed_with_a_wrong_raw_size(tmp_path):
    path = write_pcd(tmp_path / "c.pcd", POINTS, "binary_compressed")
    raw = path.read_bytes()
    at = raw.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n")
    packed, _ = struct.unpack("<II", raw[at : at + 8])
    path.write_bytes(raw[:at] + struct.pack("<II", packed, 5) + raw[at + 8 :])
    with pytest.raises(DataError, match="raw bytes: expected"):
        read_cloud(path)


def _scene(path, **params):
    perception = {"name": "rgbd", "workspace": [[0.25, -0.75, 0.6], [1.2, 0.75, 1.3]]}
    return lfd.create("scene", "cloud", path=str(path), perception=perception, **params)


def test_scene_cloud_in_the_robot_frame(tmp_path):
    path = write_pcd(tmp_path / "view.pcd", tabletop(), "binary")
    seen = _scene(path, frame="robot").perceive()
    assert len(seen) == 3
    details = _scene(path, frame="robot")
    details.perceive()
    assert {"detections", "cloud"} <= set(details.perception_details())


def test_scene_cloud_in_the_camera_frame_is_placed_by_the_camera_pose(tmp_path):
    camera = {"position": [0.6, 0.0, 1.8], "target": [0.72, 0.0, 0.75]}
    pose = look_at(camera["position"], camera["target"])
    world = tabletop()
    in_camera = (world - pose[:3, 3]) @ pose[:3, :3]
    path = write_ply(tmp_path / "view.ply", in_camera)
    seen = _scene(path, camera=camera).perceive()
    np.testing.assert_allclose(sorted(o.pose[0] for o in seen), [0.65, 0.65, 0.75], atol=0.003)
    # in millimetres: refused, then read with scene.scale
    mm = write_ply(tmp_path / "mm.ply", in_camera * 1000)
    with pytest.raises(DataError, match="millimetres"):
        _scene(mm, camera=camera).perceive()
    assert len(_scene(mm, camera=camera, scale=0.001).perceive()) == 3


def test_scene_cloud_refuses_a_missing_camera_pose_and_a_truth_perception(tmp_path):
    path = write_pcd(tmp_path / "view.pcd", tabletop(), "binary")
    with pytest.raises(ParameterError, match="needs the camera's pose"):
        _scene(path).perceive()
    truth = lfd.create("scene", "cloud", path=str(path), frame="robot", perception={"name": "truth"})
    with pytest.raises(DataError, match="Use perception=rgbd"):
        truth.perceive()
    with pytest.raises(ParameterError, match=r"needs scene\.path"):
        lfd.create("scene", "cloud").perceive()
