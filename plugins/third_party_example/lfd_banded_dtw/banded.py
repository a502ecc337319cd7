"""DTW restricted to a Sakoe-Chiba band, vectorised over anti-diagonals in numpy.

With ``window=None`` the band covers the whole matrix and the result is exact
DTW under lfd's cost definition (see ``lfd.stages.DTW``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.params import Interval
from lfd.stages import DTW


def _accumulated(a: np.ndarray, b: np.ndarray, cost: str, window: int | None, per_dim: bool) -> np.ndarray:
    """Accumulated cost matrix, (n + 1, m + 1, D) per dimension or (n + 1, m + 1, 1) summed."""
    n, m = len(a), len(b)
    local = np.abs(a[:, None, :] - b[None, :, :])
    if cost == "squared":
        local = local**2
    if not per_dim:
        local = local.sum(axis=2, keepdims=True)
    acc = np.full((n + 1, m + 1, local.shape[2]), np.inf)
    acc[0, 0] = 0.0
    band = max(window if window is not None else max(n, m), abs(n - m))
    for k in range(2, n + m + 1):  # anti-diagonal i + j = k, 1-based
        i = np.arange(max(1, k - m), min(n, k - 1) + 1)
        j = k - i
        keep = np.abs(i - j) <= band
        i, j = i[keep], j[keep]
        best = np.minimum(np.minimum(acc[i - 1, j], acc[i, j - 1]), acc[i - 1, j - 1])
        acc[i, j] = local[i - 1, j - 1] + best
    return acc


class BandedDTW(DTW):
    """DTW within ``|i - j| <= window`` (``None``: no band, exact DTW).

    Parameters
    ----------
    cost : {"squared", "absolute"}
    window : int or None
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **DTW._parameter_constraints,  # cost, declared once for every backend
        "window": [Interval(int, 1, None), None],
    }

    def __init__(self, cost: str = "squared", window: int | None = None) -> None:
        self.cost = cost
        self.window = window

    def pairwise_block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        out = np.zeros((len(rows), len(cols), np.asarray(rows[0]).shape[1]))
        symmetric = rows is cols
        for r, a in enumerate(rows):
            for c, b in enumerate(cols):
                if symmetric and c <= r:
                    out[r, c] = out[c, r] if c < r else 0.0
                    continue
                d = _accumulated(np.asarray(a, float), np.asarray(b, float), self.cost, self.window, True)[-1, -1]
                out[r, c] = np.sqrt(d) if self.cost == "squared" else d
        return out

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        acc = _accumulated(np.asarray(a, float), np.asarray(b, float), self.cost, self.window, False)[:, :, 0]
        i, j = len(a), len(b)
        steps = [(i - 1, j - 1)]
        while (i, j) != (1, 1):
            moves = [(i - 1, j - 1), (i - 1, j), (i, j - 1)]
            i, j = min(moves, key=lambda ij: acc[ij])
            steps.append((i - 1, j - 1))
        return np.array(steps[::-1], dtype=np.int64)
