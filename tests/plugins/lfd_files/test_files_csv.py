"""The files source on CSV folders: the layout most users have."""

from __future__ import annotations

import numpy as np
import pytest

from tests.plugins.lfd_files.helpers import load

HEADER = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"]


def test_header_decides_the_column_order(write_csv, pose_rows, tmp_path):
    rows = pose_rows(20)
    order = [7, 4, 0, 3, 1, 6, 2, 5]  # qw, qx, t, z, x, qz, y, qy
    write_csv("shuffled.csv", [HEADER[i] for i in order], rows[:, order])
    (rec,) = load(tmp_path)
    stream = rec.arms["left"]
    np.testing.assert_allclose(stream.t, rows[:, 0])
    np.testing.assert_allclose(stream.pose, rows[:, 1:], atol=1e-12)
    assert rec.name == "shuffled.csv"
    detected = rec.meta.pop("detected")
    assert rec.meta == {"source": "files", "file": str(tmp_path / "shuffled.csv"), "format": "csv", "index": 0}
    assert detected["format"] == "csv" and detected["units"] == "m"
    assert detected["quaternion"] == "wxzy"  # the header's order: qw, qx, (t, z, x,) qz, (y,) qy
    assert "quaternion wxzy: as named by the header" in detected["why"]
    assert "clock: the file's t column" in detected["why"]
    assert not stream.has_gripper_events and stream.joints is None


def test_folder_reads_every_csv_in_name_order_and_skips_other_files(write_csv, pose_rows, tmp_path):
    for name, seed in (("b.csv", 1), ("a.csv", 2), ("c.csv", 3)):
        write_csv(name, HEADER, pose_rows(10, seed))
    (tmp_path / "README.md").write_text("# not data\n")
    (tmp_path / "notes.txt").write_text("a licence text, not a recording\n")
    recs = load(tmp_path)
    assert [r.name for r in recs] == ["a.csv", "b.csv", "c.csv"]
    np.testing.assert_allclose(recs[0].arms["left"].pose, pose_rows(10, 2)[:, 1:], atol=1e-12)
    assert [r.name for r in load(tmp_path, pattern="[ab].csv")] == ["a.csv", "b.csv"]


def test_pattern_can_recurse_into_subfolders(write_csv, pose_rows, tmp_path):
    write_csv("day1/x.csv", HEADER, pose_rows(10))
    write_csv("day2/y.csv", HEADER, pose_rows(10))
    assert [r.name for r in load(tmp_path, pattern="**/*.csv")] == ["x.csv", "y.csv"]


def test_missing_t_uses_rate_hz(write_csv, pose_rows, tmp_path):
    path = write_csv("no_t.csv", HEADER[1:], pose_rows(12)[:, 1:])
    np.testing.assert_allclose(load(path)[0].arms["left"].t, np.arange(12) / 100.0)  # the csv default
    np.testing.assert_allclose(load(path, rate_hz=25.0)[0].arms["left"].t, np.arange(12) / 25.0)


def test_long_format_splits_both_arms_by_the_arm_column(write_csv, pose_rows, tmp_path):
    left, right = pose_rows(10, 1), pose_rows(10, 2)
    right[:, 1] *= -1.0
    rows = []
    for k in range(10):  # interleaved, as a dual-arm logger writes them
        rows.append(["left", *left[k], int(3 <= k < 7)])
        rows.append(["right", *right[k], int(k >= 5)])
    path = write_csv("both.csv", ["arm", *HEADER, "gripper"], rows)
    (rec,) = load(path, arm="right")  # the arm column wins over the arm option
    assert set(rec.arms) == {"left", "right"}
    np.testing.assert_allclose(rec.arms["right"].pose, right[:, 1:], atol=1e-12)
    np.testing.assert_allclose(rec.arms["left"].t, left[:, 0])
    assert rec.arms["left"].gripper.tolist() == [3 <= k < 7 for k in range(10)]
    assert rec.arms["right"].gripper.tolist() == [k >= 5 for k in range(10)]


def test_single_arm_file_loads_as_the_arm_option(write_csv, pose_rows, tmp_path):
    path = write_csv("one.csv", HEADER, pose_rows(10))
    assert list(load(path)[0].arms) == ["left"]
    assert list(load(path, arm="right")[0].arms) == ["right"]


def test_gripper_words_joints_and_ignored_columns(write_csv, pose_rows, tmp_path):
    rows = pose_rows(8)
    grip = ["false", "false", "TRUE", "true", "true", "0", "0", "0"]
    joints = np.arange(16, dtype=float).reshape(8, 2)
    table = [[*rows[k], grip[k], joints[k, 1], "comment", joints[k, 0]] for k in range(8)]
    path = write_csv("extras.csv", [*HEADER, "gripper", "joint_1", "_note", "joint_0"], table)
    stream = load(path)[0].arms["left"]
    assert stream.gripper.tolist() == [False, False, True, True, True, False, False, False]
    np.testing.assert_allclose(stream.joints, joints)  # ordered by joint index, not by column


def test_columns_option_replaces_header_and_names_headerless_files(write_csv, pose_rows, tmp_path):
    rows = pose_rows(10)
    wxyz = rows[:, [0, 1, 2, 3, 7, 4, 5, 6]]
    names = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"]
    headerless = write_csv("raw.csv", None, wxyz)
    named = write_csv("named.csv", ["time", "a", "b", "c", "d", "e", "f", "g"], wxyz)
    for path in (headerless, named):
        np.testing.assert_allclose(load(path, columns=names)[0].arms["left"].pose, rows[:, 1:], atol=1e-12)
    # without a header and without columns: x, y, z, qx, qy, qz, qw
    plain = write_csv("plain.csv", None, rows[:, 1:])
    np.testing.assert_allclose(load(plain)[0].arms["left"].pose, rows[:, 1:], atol=1e-12)


def test_quaternion_option_states_the_file_order(write_csv, pose_rows, tmp_path):
    rows = pose_rows(10)
    wxyz = rows[:, [0, 1, 2, 3, 7, 4, 5, 6]]
    path = write_csv("mislabelled.csv", HEADER, wxyz)  # a header that says x-first over w-first data
    np.testing.assert_allclose(load(path, quaternion="wxyz")[0].arms["left"].pose, rows[:, 1:], atol=1e-12)
    assert not np.allclose(load(path)[0].arms["left"].pose, rows[:, 1:])


@pytest.mark.parametrize(("units", "scale"), [("m", 1.0), ("cm", 0.01), ("mm", 0.001)])
def test_units_convert_positions_to_metres(write_csv, pose_rows, tmp_path, units, scale):
    rows = pose_rows(10)
    path = write_csv("u.csv", HEADER, rows)
    pose = load(path, units=units)[0].arms["left"].pose
    np.testing.assert_allclose(pose[:, :3], rows[:, 1:4] * scale)
    np.testing.assert_allclose(pose[:, 3:], rows[:, 4:], atol=1e-12)  # orientations are unit-free


def test_gripper_width_in_file_units_against_the_threshold_in_metres(write_csv, pose_rows, tmp_path):
    rows = pose_rows(6)
    width_mm = [80, 80, 30, 30, 60, 80]
    path = write_csv("w.csv", [*HEADER, "gripper_width"], [[*rows[k], width_mm[k]] for k in range(6)])
    stream = load(path, units="mm")[0].arms["left"]
    assert stream.gripper.tolist() == [False, False, True, True, False, False]
    assert load(path, units="mm", gripper_threshold=0.07)[0].arms["left"].gripper.tolist()[4] is True


def test_quaternions_become_sign_continuous_and_nearly_unit_ones_unit(write_csv, pose_rows, tmp_path):
    rows = pose_rows(10)
    flipped = rows.copy()
    flipped[4:7, 4:] *= -1.0  # the same rotations, the other hemisphere
    flipped[2, 4:] *= 1.03  # a rounding-level deviation from unit norm
    path = write_csv("flip.csv", HEADER, flipped)
    quat = load(path)[0].arms["left"].pose[:, 3:]
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat, rows[:, 4:], atol=1e-12)
    assert (np.einsum("ij,ij->i", quat[1:], quat[:-1]) > 0).all()


def test_semicolon_delimiter_comments_and_blank_lines(tmp_path, pose_rows):
    rows = pose_rows(6)
    text = "# exported by a logger\n" + ";".join(HEADER) + "\n\n"
    text += "\n".join(";".join(f"{v:.17g}" for v in row) for row in rows) + "\n"
    (tmp_path / "semi.csv").write_text(text)
    np.testing.assert_allclose(load(tmp_path / "semi.csv")[0].arms["left"].pose, rows[:, 1:], atol=1e-12)
