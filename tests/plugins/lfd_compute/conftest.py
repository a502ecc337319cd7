"""A small pure-numpy DTW backend, so that the compute slot is tested on its own.

``ToyDTW`` follows the cost definition of :class:`lfd.stages.DTW` (squared
cost, square-rooted per-dimension distance), vectorised over the dimensions.
It counts its calls, so tests can check which pairs each compute plugin asked for.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from lfd.stages import DTW


def dtw_per_dimension(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-dimension DTW distances between ``a`` (n, D) and ``b`` (m, D), shape (D,)."""
    n, m = len(a), len(b)
    acc = np.full((n + 1, m + 1, a.shape[1]), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        cost = (a[i - 1][None, :] - b) ** 2  # (m, D)
        for j in range(1, m + 1):
            acc[i, j] = cost[j - 1] + np.minimum(np.minimum(acc[i - 1, j], acc[i, j - 1]), acc[i - 1, j - 1])
    return np.sqrt(acc[n, m])


class ToyDTW(DTW):
    """Reference backend: a double loop over pairs. ``calls`` records (kind, R, C)."""

    def __init__(self, cost: str = "squared") -> None:
        self.cost = cost
        self.calls: list[tuple[str, int, int]] = []

    def pairwise(self, series: Sequence[np.ndarray]) -> np.ndarray:
        self.calls.append(("pairwise", len(series), len(series)))
        return self._block(series, series)

    def pairwise_block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        self.calls.append(("block", len(rows), len(cols)))
        return self._block(rows, cols)

    def _block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        return np.array([[dtw_per_dimension(a, b) for b in cols] for a in rows]).reshape(
            len(rows), len(cols), rows[0].shape[1]
        )

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        raise NotImplementedError("the compute tests need no warping path")


def make_series(n: int, seed: int, dims: int = 7, lengths: tuple[int, int] = (6, 13)) -> list[np.ndarray]:
    """``n`` random-walk series of different lengths, (n_i, dims) each."""
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.normal(size=(int(rng.integers(*lengths)), dims)), axis=0) for _ in range(n)]


@pytest.fixture
def toy_dtw() -> ToyDTW:
    return ToyDTW()


@pytest.fixture
def series() -> list[np.ndarray]:
    """13 series: not a multiple of the block sizes used in the tests."""
    return make_series(13, seed=7)


@pytest.fixture
def series_factory():
    """``make_series(n, seed, dims=7, lengths=(6, 13))`` for tests that need other sizes."""
    return make_series
