"""lfd.maths.filters against the scipy filters they stand in for (same edges, same windows)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d, median_filter, uniform_filter1d
from scipy.signal import savgol_filter

from lfd.maths.filters import gaussian_smooth, moving_mean, moving_median, savgol_smooth

RNG = np.random.default_rng(20261222)


@pytest.mark.parametrize("n", [1, 2, 7, 200])
@pytest.mark.parametrize("size", [1, 2, 5, 10, 31])
def test_moving_mean_is_scipys_uniform_filter(n: int, size: int) -> None:
    x = RNG.normal(size=n)
    np.testing.assert_allclose(moving_mean(x, size), uniform_filter1d(x, size, mode="nearest"), atol=1e-12)


@pytest.mark.parametrize("n", [1, 6, 150])
@pytest.mark.parametrize("size", [1, 3, 9, 41])
def test_moving_median_is_scipys_median_filter(n: int, size: int) -> None:
    x = RNG.normal(size=(n, 3))
    expected = median_filter(x, size=(size, 1), mode="nearest")
    np.testing.assert_allclose(moving_median(x, size), expected, atol=1e-12)


@pytest.mark.parametrize("n", [1, 5, 300])
@pytest.mark.parametrize("sigma", [0.3, 1.0, 2.5, 12.0])
def test_gaussian_smooth_is_scipys_gaussian_filter(n: int, sigma: float) -> None:
    x = RNG.normal(size=(n, 3))
    np.testing.assert_allclose(gaussian_smooth(x, sigma), gaussian_filter1d(x, sigma, axis=0), atol=1e-12)


@pytest.mark.parametrize("n", [9, 40, 250])
@pytest.mark.parametrize("window", [5, 9, 21])
def test_savgol_smooth_is_scipys_savgol_filter(n: int, window: int) -> None:
    if n <= window:
        pytest.skip("the quality report uses the fit only on signals longer than its window")
    x = np.cumsum(RNG.normal(size=(n, 3)), axis=0)
    expected = savgol_filter(x, window, 3, axis=0, mode="nearest")
    np.testing.assert_allclose(savgol_smooth(x, window, 3), expected, atol=1e-9)


def test_a_smoothed_sine_keeps_its_slow_part_and_loses_its_wobble() -> None:
    t = np.linspace(0.0, 4.0, 401)
    slow, fast = np.sin(t), 0.01 * np.sin(2 * np.pi * 8 * t)
    smooth = savgol_smooth(np.c_[slow + fast], 51, 3)[:, 0]
    assert np.abs(smooth - slow)[30:-30].max() < 0.003  # the wobble's 10 mm mostly gone
