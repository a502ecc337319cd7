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
