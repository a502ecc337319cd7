"""Smoothing filters of 1-D signals along their first axis, in numpy.

The quality report needs four of scipy's filters (a moving mean, a moving median, a Gaussian and a
Savitzky-Golay fit). Importing ``scipy.ndimage`` and ``scipy.signal`` takes about 1 s, more than the
report itself on the paper's data, so these are written here with the same edge rules as scipy's:
``nearest`` repeats the edge sample, ``reflect`` mirrors about the edge (``d c b a | a b c d``).
``tests/maths/test_filters.py`` checks each against scipy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["gaussian_smooth", "moving_mean", "moving_median", "savgol_smooth"]


def _weighted_window_sum(padded: np.ndarray, weights: np.ndarray, n: int) -> np.ndarray:
    """``out[i] = sum_k weights[k] * padded[i + k]`` for i < n (a correlation along axis 0)."""
    out = np.zeros((n, *padded.shape[1:]), dtype=float)
    for k, w in enumerate(weights):
        out += w * padded[k : k + n]
    return out


def moving_mean(x: np.ndarray, size: int) -> np.ndarray:
    """Mean over a window of ``size`` samples, edges repeated (scipy's ``uniform_filter1d(x, size, mode="nearest")``).

    Parameters
    ----------
    x : ndarray, shape (n,)
    size : int
        At least 1; an even window reaches one sample further back than forward, as scipy's does.

    Returns
    -------
    ndarray, shape (n,)
    """
    x = np.asarray(x, dtype=float)
    left = size // 2
    padded = np.pad(x, (left, size - 1 - left), mode="edge")
    return _weighted_window_sum(padded, np.full(size, 1.0 / size), len(x))


def moving_median(x: np.ndarray, size: int) -> np.ndarray:
    """Median over a window of ``size`` (odd) samples along axis 0, edges repeated.

    scipy's ``median_filter(x, size=(size, 1), mode="nearest")``.

    Parameters
    ----------
    x : ndarray, shape (n, d)
    size : int
        Odd, at least 1.

    Returns
    -------
    ndarray, shape (n, d)
    """
    x = np.asarray(x, dtype=float)
    half = size // 2
    padded = np.pad(x, [(half, half)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, size, axis=0)  # (n, d, size)
    return np.median(windows, axis=-1)


def gaussian_smooth(x: np.ndarray, sigma: float, truncate: float = 4.0) -> np.ndarray:
    """Gaussian smoothing along axis 0, edges mirrored (scipy's ``gaussian_filter1d(x, sigma, axis=0)``).

    Parameters
    ----------
    x : ndarray, shape (n, d)
    sigma : float
        In samples, > 0.
    truncate : float
        The kernel reaches ``truncate`` standard deviations.

    Returns
    -------
    ndarray, shape (n, d)
    """
    x = np.asarray(x, dtype=float)
    radius = int(truncate * float(sigma) + 0.5)
    offsets = np.arange(-radius, radius + 1)
    weights = np.exp(-0.5 * (offsets / float(sigma)) ** 2)
    weights /= weights.sum()
    padded = np.pad(x, [(radius, radius)] + [(0, 0)] * (x.ndim - 1), mode="symmetric")
    return _weighted_window_sum(padded, weights, len(x))


def savgol_smooth(x: np.ndarray, window: int, order: int) -> np.ndarray:
    """The value of a least-squares polynomial fit over a sliding window, edges repeated.

    scipy's ``savgol_filter(x, window, order, axis=0, mode="nearest")``.

    Parameters
    ----------
    x : ndarray, shape (n, d)
    window : int
        Odd, greater than ``order``.
    order : int
        The polynomial's degree.

    Returns
    -------
    ndarray, shape (n, d)
    """
    x = np.asarray(x, dtype=float)
    half = window // 2
    offsets = np.arange(-half, half + 1, dtype=float)
    vander = offsets ** np.arange(order + 1)[:, None]  # (order + 1, window)
    unit = np.zeros(order + 1)
    unit[0] = 1.0
    weights = np.linalg.lstsq(vander, unit, rcond=None)[0]  # the fit's value at the window's centre
    padded = np.pad(x, [(half, half)] + [(0, 0)] * (x.ndim - 1), mode="edge")
    return _weighted_window_sum(padded, weights, len(x))
