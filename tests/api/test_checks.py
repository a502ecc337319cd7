"""The input checks that every DTW backend shares (lfd/checks.py): series, pairs, blocks."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import checks
from lfd.errors import DataError


def test_check_series_converts_to_contiguous_float64():
    out = checks.check_series([np.arange(6).reshape(2, 3).T, [[1, 2]]])
    assert all(x.dtype == np.float64 and x.flags.c_contiguous for x in out)


@pytest.mark.parametrize(
    ("series", "match"),
    [
        ([], r"DTW received no series: expected at least one \(n, D\) array"),
        ([np.zeros(5)], r"DTW series\[0\] is not 2-D: expected shape \(n_samples, n_dims\), received shape \(5,\)"),
        ([np.zeros((2, 2, 2))], r"is not 2-D: .* received shape \(2, 2, 2\)\. Reshape it"),
        (
            [np.zeros((3, 7)), np.zeros((0, 7))],
            r"DTW series\[1\] has no samples: expected at least 1 sample, "
            r"received shape \(0, 7\)",
        ),
        (
            [np.zeros((3, 7)), np.zeros((4, 6))],
            r"DTW series\[1\] has 6 dimensions but series\[0\] has 7: expected the "
            r"same number of columns",
        ),
        (
            [np.array([[0.0, 1.0], [np.nan, 2.0]])],
            r"DTW series\[0\] has a non-finite value \(NaN or inf\) at sample 1, "
            r"dimension 0: expected finite numbers, received nan",
        ),
        ([np.array([[0.0, np.inf]])], r"at sample 0, dimension 1: expected finite numbers, received inf"),
        ([np.array([["a", "b"]])], r"DTW series\[0\] is not numeric: expected a 2-D float array"),
    ],
)
def test_check_series_errors(series, match):
    with pytest.raises(DataError, match=match):
        checks.check_series(series)


def test_check_pair_and_dims_errors():
    with pytest.raises(DataError, match=r"DTW a have 2 dimensions but b have 3: expected the same number"):
        checks.check_pair(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(DataError, match=r"DTW b\[0\] is not 2-D"):
        checks.check_pair(np.zeros((3, 2)), np.zeros(3))


# --------------------------------------------------------------------------- absurd values, complex arrays
def _stream(n: int = 20, scale: float = 1.0, t_scale: float = 1.0, t0: float = 0.0):
    from lfd.types import ArmStream

    pose = np.tile([0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0], (n, 1))
    pose[:, :3] *= scale
    return ArmStream(t=t0 + t_scale * np.arange(n) / 100.0, pose=pose, gripper=np.zeros(n, bool))


@pytest.mark.parametrize(
    ("stream", "match"),
    [
        (
            lambda: _stream(scale=1e200),
            r"Recording 'r', arm 'left', has an absurd position at sample 0: expected \|z\| <= 10000 m "
            r"\(positions in metres\), received 3e\+199\. Check the position columns and their units",
        ),
        (lambda: _stream(scale=1e5), r"has an absurd position at sample 0: expected \|z\| <= 10000 m"),
        (
            lambda: _stream(t_scale=1e300, t0=1e300),
            r"Recording 'r', arm 'left', lasts 1\.9e\+299 s: expected one demonstration of at most 1e\+06 s, "
            r"received t from 1e\+300 to 2\.9e\+299|lasts .* s: expected one demonstration of at most 1e\+06 s",
        ),
        (lambda: _stream(t_scale=1e7), r"lasts 1\.9e\+06 s: expected one demonstration of at most 1e\+06 s"),
    ],
)
def test_absurd_magnitudes_are_refused_at_the_border(stream, match):
    with pytest.raises(DataError, match=match):
        checks.check_stream(stream(), "Recording 'r', arm 'left',")


def test_plausible_magnitudes_pass():
    checks.check_stream(_stream(scale=100.0, t0=1.7e9), "r")  # a 30 m frame; seconds since 1970


def test_complex_arrays_are_refused_not_truncated():
    from lfd.types import ArmStream

    pose = np.tile([0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0], (10, 1)) + 0j
    with pytest.raises(DataError, match=r"ArmStream\.pose holds complex values \(complex128\): expected real numbers"):
        ArmStream(t=np.arange(10.0), pose=pose, gripper=np.zeros(10, bool))
    with pytest.raises(DataError, match=r"ArmStream\.t is not an array of float64: expected numbers"):
        ArmStream(t=[1j] * 10, pose=pose.real, gripper=np.zeros(10, bool))
    with pytest.raises(DataError, match=r"DTW series\[0\] holds complex128 values: expected real numbers"):
        checks.check_series([np.zeros((3, 2)) + 1j])
    with pytest.raises(DataError, match=r"'x' holds object values: expected real numbers"):
        checks.check_real(np.array([None, 1.0]), "'x'")


def test_no_recordings_is_a_clear_error():
    with pytest.raises(DataError, match=r"No recordings to learn from: source=files \(a\.npz\) gave 0 recordings"):
        checks.require_recordings([], "source=files (a.npz)")


@pytest.mark.parametrize(
    ("distances", "match"),
    [
        (np.full((2, 2, 7), np.nan), r"returned the distance nan between series 0 and 0 in dimension 0: expected"),
        (-np.ones((2, 2, 7)), r"returned the distance -1\.0 between series 0 and 0 in dimension 0"),
        (np.zeros((2, 3, 7)), r"returned distances of shape \(2, 3, 7\) and dtype float64: expected a real \("),
        (np.zeros((2, 2, 7), complex), r"returned distances of shape \(2, 2, 7\) and dtype complex128: expected"),
    ],
)
def test_distances_a_backend_returns_are_checked(distances, match):
    from lfd.errors import PluginError

    with pytest.raises(PluginError, match=r"DTW backend X " + match):
        checks.check_distances(distances, 2, "DTW backend X")


def test_repairs_are_counted_inside_the_block_and_logged(caplog):
    import logging

    with caplog.at_level(logging.INFO, logger="lfd.repairs"):
        with checks.counting_repairs() as counts:
            checks.repaired("quaternion_sign_flips", 3, "arm 'left'")
            checks.repaired("quaternion_sign_flips", 2, "arm 'right'")
            checks.repaired("dropped_duplicate_samples", 0, "nowhere")  # nothing to report
        checks.repaired("quaternion_sign_flips", 7, "outside")  # no counter: logged only
    assert counts == {"quaternion_sign_flips": 5}
    assert [r.getMessage() for r in caplog.records] == [
        "repaired arm 'left': 3 quaternion sign flips",
        "repaired arm 'right': 2 quaternion sign flips",
        "repaired outside: 7 quaternion sign flips",
    ]
