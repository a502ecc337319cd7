"""Bad input to the files source: every message names the file, the sample and the fix."""

from __future__ import annotations

import re

import numpy as np
import pytest

import lfd
from lfd.checks import streams_for_arm
from lfd.errors import DataError, ParameterError
from tests.plugins.lfd_files.helpers import load

HEADER = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"]


# --- content checks (lfd.checks), reached through real CSV files -------------------------


def test_nan_sample_names_the_recording_and_the_sample(write_csv, pose_rows):
    rows = pose_rows(10).astype(object)
    rows[6, 2] = "nan"
    path = write_csv("nan.csv", HEADER, rows)
    with pytest.raises(
        DataError,
        match=r"Recording 'nan.csv', arm 'left', has a non-finite value .* in 'pose' at sample 6.*interpolate",
    ):
        load(path)


def test_empty_cell_is_a_non_finite_sample(write_csv, pose_rows):
    rows = pose_rows(10).astype(object)
    rows[3, 3] = ""
    with pytest.raises(DataError, match=r"'gap.csv'.*non-finite.*at sample 3"):
        load(write_csv("gap.csv", HEADER, rows))


def test_inf_time_is_reported(write_csv, pose_rows):
    rows = pose_rows(10).astype(object)
    rows[8, 0] = "inf"
    with pytest.raises(DataError, match=r"'inf.csv'.*non-finite value \(NaN or inf\) in 't' at sample 8"):
        load(write_csv("inf.csv", HEADER, rows))


def test_non_monotonic_time(write_csv, pose_rows):
    rows = pose_rows(10)
    rows[5, 0] = rows[3, 0]
    with pytest.raises(DataError, match=r"'back.csv'.*non-monotonic time at sample 5.*Sort the samples"):
        load(write_csv("back.csv", HEADER, rows))


@pytest.mark.parametrize(("quat", "norm"), [((0, 0, 0, 0), "0"), ((0, 0, 0, 2), "2")])
def test_zero_or_far_from_unit_quaternion(write_csv, pose_rows, quat, norm):
    rows = pose_rows(10)
    rows[4, 4:] = quat
    with pytest.raises(
        DataError, match=rf"'q.csv'.*broken quaternion at sample 4.*received norm {norm}\b.*quaternion option"
    ):
        load(write_csv("q.csv", HEADER, rows))


def test_too_short_recording(write_csv, pose_rows):
    with pytest.raises(
        DataError, match=r"'short.csv', arm 'left', is too short: expected at least 5 samples, received 3"
    ):
        load(write_csv("short.csv", HEADER, pose_rows(3)))


def test_too_few_demonstrations_for_an_arm(write_csv, pose_rows, tmp_path):
    write_csv("a.csv", HEADER, pose_rows(10))
    write_csv("b.csv", ["arm", *HEADER], [["right", *row] for row in pose_rows(10)])
    recordings = load(tmp_path)
    with pytest.raises(
        DataError, match=r"Too few demonstrations for arm 'left': expected at least 2, received 1 \(\['a.csv'\]\)"
    ):
        streams_for_arm(recordings, "left")
    assert len(streams_for_arm(recordings, "right", minimum=1)) == 1


# --- paths and folders ---------------------------------------------------------------------------


def test_nonexistent_path(tmp_path):
    with pytest.raises(DataError, match=r"source.path '.*nowhere' does not exist.*absolute path"):
        load(tmp_path / "nowhere")


def test_empty_folder_lists_what_it_skipped(tmp_path):
    (tmp_path / "README.md").write_text("no data here")
    with pytest.raises(
        DataError,
        match=r"holds no recordings: expected files matching '\*' ending in .*'.csv'.*\['README.md'\].*source.pattern",
    ):
        load(tmp_path)


def test_explicit_format_reads_only_its_extensions(write_csv, pose_rows, tmp_path):
    write_csv("a.csv", HEADER, pose_rows(10))
    with pytest.raises(DataError, match=r"holds no recordings: expected files .* ending in \['.npy'\]"):
        load(tmp_path, format="robottasks9")


def test_unknown_extension_of_a_named_file(tmp_path):
    path = tmp_path / "demo.xlsx"
    path.write_bytes(b"PK\x03\x04")
    with pytest.raises(DataError, match=r"unknown extension '.xlsx'.*set source.format"):
        load(path)


def test_txt_file_reads_as_csv_when_asked(tmp_path, pose_rows):
    path = tmp_path / "demo.txt"
    path.write_text(",".join(HEADER) + "\n" + "\n".join(",".join(map(str, r)) for r in pose_rows(6)))
    with pytest.raises(DataError, match=r"unknown extension '.txt'"):
        load(path)
    assert len(load(path, format="csv")[0].arms["left"]) == 6


def test_format_that_does_not_fit_the_file(write_csv, pose_rows):
    path = write_csv("a.csv", HEADER, pose_rows(10))
    with pytest.raises(DataError, match=r"'.*a.csv' cannot be read as a numpy file: expected a valid file.*Re-export"):
        load(path, format="robottasks9")
    with pytest.raises(DataError, match=r"'.*a.csv' cannot be read as a MATLAB .mat file"):
        load(path, format="baxter_valve")


# --- CSV layout --------------------------------------------------------------------------------


def test_header_without_xyz(write_csv, pose_rows):
    path = write_csv("noxyz.csv", ["t", "px", "py", "pz", "qx", "qy", "qz", "qw"], pose_rows(6))
    with pytest.raises(
        DataError, match=r"'.*noxyz.csv' \(csv\) has unknown column\(s\) \['px', 'py', 'pz'\].*prefix the ones to skip"
    ):
        load(path)


def test_header_without_position(write_csv, pose_rows):
    path = write_csv("rot.csv", ["t", "qx", "qy", "qz", "qw"], pose_rows(6)[:, [0, 4, 5, 6, 7]])
    with pytest.raises(DataError, match=r"'.*rot.csv' \(csv\) has no column\(s\) \['x', 'y', 'z'\]: expected x, y, z"):
        load(path)


def test_header_without_quaternion(write_csv, pose_rows):
    path = write_csv("pos.csv", ["t", "x", "y", "z"], pose_rows(6)[:, :4])
    with pytest.raises(DataError, match=r"has no column\(s\) \['qx', 'qy', 'qz', 'qw'\].*position-only data"):
        load(path)


def test_duplicated_column(write_csv, pose_rows):
    rows = pose_rows(6)
    path = write_csv("dup.csv", [*HEADER, "x"], np.hstack([rows, rows[:, 1:2]]))
    with pytest.raises(DataError, match=r"names column\(s\) \['x'\] more than once"):
        load(path)


def test_columns_option_of_the_wrong_length(write_csv, pose_rows):
    path = write_csv("a.csv", HEADER, pose_rows(6))
    with pytest.raises(DataError, match=r"\(csv\) has 8 columns but 7 names.*Pass source.columns=\[...\] with 8 names"):
        load(path, columns=HEADER[1:])


def test_ragged_line(write_csv, pose_rows):
    rows = [list(r) for r in pose_rows(6)]
    rows[2] = rows[2][:5]
    with pytest.raises(DataError, match=r"line 4 \(sample 2\) has 5 fields: expected 8"):
        load(write_csv("ragged.csv", HEADER, rows))


def test_text_in_a_number_column(write_csv, pose_rows):
    rows = pose_rows(6).astype(object)
    rows[1, 2] = "abc"
    with pytest.raises(DataError, match=r"line 3 \(sample 1\), column 'y' holds 'abc': expected a plain ASCII decimal"):
        load(write_csv("text.csv", HEADER, rows))


def test_unknown_arm_label(write_csv, pose_rows):
    rows = [["left", *r] for r in pose_rows(6)]
    rows[3][0] = "middle"
    with pytest.raises(DataError, match=r"line 5 \(sample 3\) names arm 'middle': expected one of \['left', 'right'\]"):
        load(write_csv("arm.csv", ["arm", *HEADER], rows))


def test_bad_gripper_value(write_csv, pose_rows):
    rows = [[*r, 0] for r in pose_rows(6)]
    rows[2][-1] = 0.5
    with pytest.raises(DataError, match=r"'gripper' column holds 0.5 at sample 2: expected 1/true.*'gripper_width'"):
        load(write_csv("g.csv", [*HEADER, "gripper"], rows))


def test_non_finite_gripper_width(write_csv, pose_rows):
    rows = [[*r, 0.08] for r in pose_rows(6)]
    rows[4][-1] = "nan"
    with pytest.raises(DataError, match=r"'gripper_width' is not finite at sample 4"):
        load(write_csv("gw.csv", [*HEADER, "gripper_width"], rows))


@pytest.mark.parametrize("content", ["", ",".join(HEADER) + "\n"])
def test_csv_without_samples(tmp_path, content):
    (tmp_path / "empty.csv").write_text(content)
    with pytest.raises(DataError, match=r"'.*empty.csv' \(csv\) has no samples.*Remove the file or fill it"):
        load(tmp_path / "empty.csv")


def test_csv_that_is_not_text(tmp_path):
    (tmp_path / "binary.csv").write_bytes(b"\xff\xfe\x00\x81" * 10)
    with pytest.raises(DataError, match=r"cannot be read as CSV text: expected UTF-8 text"):
        load(tmp_path / "binary.csv")


# --- parameters ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "value", "text"),
    [
        ("format", "xls", r"'format' parameter of FilesSource must be one of 'auto', 'robottasks9'"),
        ("quaternion", "zyxw", r"'quaternion' parameter of FilesSource must be one of 'auto', 'xyzw', 'wxyz'"),
        ("units", "inch", r"'units' parameter of FilesSource must be one of 'auto', 'm', 'cm', 'mm'"),
        ("rate_hz", 0.0, r"'rate_hz' parameter of FilesSource must be a float in \(0, inf\) or the str 'auto'"),
        ("arm", "both", r"'arm' parameter of FilesSource must be one of 'left', 'right'"),
        ("gripper_threshold", -1.0, r"'gripper_threshold' parameter of FilesSource must be a float in \(0, inf\)"),
    ],
)
def test_bad_parameters(tmp_path, key, value, text):
    with pytest.raises(ParameterError, match=text):
        lfd.create("source", "files", path=str(tmp_path), **{key: value})


# --- every error names the file ------------------------------------------------------------------


def test_content_errors_name_the_file_the_recording_and_the_arm(write_csv, pose_rows, tmp_path):
    rows = pose_rows(10).astype(object)
    rows[6, 2] = "nan"
    write_csv("day1/nan.csv", HEADER, rows)
    path = tmp_path / "day1" / "nan.csv"
    with pytest.raises(DataError, match=rf"^File '{path}': Recording 'nan.csv', arm 'left', has a non-finite value"):
        load(tmp_path, pattern="**/*.csv")


def test_stack_errors_name_the_file_and_the_recording(tmp_path):
    stack = np.zeros((3, 10, 7))
    stack[..., :3] = [0.4, 0.1, 0.3]
    stack[..., 6] = 1.0
    stack[2, 4, 3:] = 0.0
    np.save(tmp_path / "s.npy", stack)
    with pytest.raises(DataError, match=r"^File '.*s.npy': Recording 's.npy#2', arm 'left', has a broken quaternion"):
        load(tmp_path / "s.npy")


@pytest.mark.parametrize("pattern", ["", "/tmp/*", "/"])
def test_patterns_that_glob_cannot_use(tmp_path, pattern):
    text = rf"source.pattern {re.escape(repr(pattern))} cannot be used in folder .*expected a relative glob"
    with pytest.raises(DataError, match=text):
        load(tmp_path, pattern=pattern)


def test_a_path_that_is_a_pipe(tmp_path):
    import os

    os.mkfifo(tmp_path / "pipe.npy")
    with pytest.raises(DataError, match=r"'.*pipe.npy' is neither a file nor a folder: .*received a special file"):
        load(tmp_path / "pipe.npy")
    (tmp_path / "a.csv").write_text("x,y,z,qx,qy,qz,qw\n" + "0.4,0.1,0.3,0,0,0,1\n" * 6)
    assert [r.name for r in load(tmp_path)] == ["a.csv"]  # a pipe inside a folder is skipped, never opened


def test_an_unreadable_file(tmp_path):
    import os

    if os.geteuid() == 0:
        pytest.skip("root reads every file")
    np.save(tmp_path / "locked.npy", np.zeros((10, 7)))
    (tmp_path / "locked.npy").chmod(0)
    with pytest.raises(DataError, match=r"'.*locked.npy' cannot be read as a numpy file: .*PermissionError"):
        load(tmp_path / "locked.npy")
