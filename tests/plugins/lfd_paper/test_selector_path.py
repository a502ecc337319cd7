"""selector=paper refuses a DTW backend's path that is not a warping path, naming the backend."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import PluginError
from lfd.stages import DTW


class PathOf(DTW):
    def __init__(self, path=None):
        self.path_ = path

    def pairwise_block(self, rows, cols):
        return np.zeros((len(rows), len(cols), rows[0].shape[1]))

    def path(self, a, b):
        return self.path_


def select(path):
    rng = np.random.default_rng(0)
    series = [rng.normal(size=(4, 7)) for _ in range(3)]
    distances = np.ones((3, 3, 7))
    distances[np.arange(3), np.arange(3)] = 0
    return lfd.create("selector", "paper").select(series, [np.arange(4.0)] * 3, distances, PathOf(path))


@pytest.mark.parametrize(
    "path",
    [
        np.array([[0, 0], [3, 3]]),  # a jump
        np.array([[0, 0], [1, 1], [2, 2]]),  # stops short
        np.array([[1, 1], [2, 2], [3, 3]]),  # starts late
        np.array([[0, 0], [1, 1], [1, 0], [2, 1], [3, 2], [3, 3]]),  # goes back
        np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]),  # floats
        np.zeros((0, 2), int),
        np.arange(4),
    ],
)
def test_a_path_that_is_no_warping_path_is_refused(path):
    with pytest.raises(
        PluginError,
        match=r"DTW backend PathOf returned a path of shape .* for series of 4 and 4 samples: expected \(P, 2\) "
        r"integer index pairs from \(0, 0\) to \(3, 3\) in steps \(1, 0\), \(0, 1\) or \(1, 1\)\. Fix its path\(\)",
    ):
        select(path)


def test_a_warping_path_is_accepted():
    selection = select(np.array([[0, 0], [1, 0], [2, 1], [2, 2], [3, 3]]))
    assert selection.path.shape == (5, 2)
