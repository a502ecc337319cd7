"""TslearnDTW: the DTW slot on top of ``tslearn.metrics``.

Conventions checked against :mod:`lfd.maths.dtw` (tests/dtw):

- per-dimension distances, ``cost="squared"``: ``cdist_dtw`` on the 1-D columns
  (variable lengths via ``to_time_series_dataset``'s NaN padding), which returns
  ``sqrt(min sum (a - b)**2)``. ``cost="absolute"``: tslearn has no absolute
  ``cdist_dtw``, so each pair and dimension goes through
  ``dtw_path_from_metric(|a_i - b_j|, metric="precomputed")``, which returns
  the plain sum (no root). Slower, but exact.
- path: ``dtw_path_from_metric(a, b, metric="sqeuclidean")`` (local cost
  ``sum_d (a_d - b_d)**2``) or ``metric="cityblock"`` (``sum_d |a_d - b_d|``).
  It holds the full (n, m) float64 matrices.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.checks import check_block, check_pair
from lfd.errors import StageUnavailableError
from lfd.stages import DTW

METRIC = {"squared": "sqeuclidean", "absolute": "cityblock"}


def _metrics() -> Any:
    """``tslearn.metrics`` or a clear error."""
    try:
        from tslearn import metrics
    except ImportError as exc:
        raise StageUnavailableError(
            f"dtw=tslearn needs the tslearn package: expected it importable, received {exc!r}. "
            "Install it (pip install 'lfd[tslearn]') or choose dtw=numba."
        ) from exc
    return metrics


class TslearnDTW(DTW):
    """DTW with ``tslearn.metrics`` (see the module docstring for the conventions).

    Parameters
    ----------
    cost : {"squared", "absolute"}
        Local cost, see :class:`lfd.stages.DTW`.
    """

    def __init__(self, cost: str = "squared") -> None:
        self.cost = cost

    def pairwise_block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        """Per-dimension distances, shape (R, C, D); pairs i < j only when ``cols is rows``."""
        self.validate_params()
        rows, cols, symmetric, n_dims = check_block(rows, cols)
        metrics = _metrics()
        if self.cost == "squared":
            return self._squared(metrics, rows, None if symmetric else cols, n_dims)
        out = np.zeros((len(rows), len(cols), n_dims))
        for i, a in enumerate(rows):
            for j, b in enumerate(cols):
                if symmetric and j <= i:
                    out[i, j] = out[j, i]  # the diagonal stays 0
                    continue
                for d in range(n_dims):
                    local = np.abs(a[:, d, None] - b[None, :, d])
                    out[i, j, d] = metrics.dtw_path_from_metric(local, metric="precomputed")[1]
        return out

    @staticmethod
    def _squared(metrics: Any, rows: list[np.ndarray], cols: list[np.ndarray] | None, n_dims: int) -> np.ndarray:
        from tslearn.utils import to_time_series_dataset

        out = []
        for d in range(n_dims):
            first = to_time_series_dataset([s[:, d] for s in rows])
            second = None if cols is None else to_time_series_dataset([s[:, d] for s in cols])
            out.append(metrics.cdist_dtw(first, second))
        return np.stack(out, axis=2)

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Optimal multi-dimensional warping path, shape (P, 2) int64."""
        self.validate_params()
        a, b = check_pair(a, b)
        steps, _ = _metrics().dtw_path_from_metric(a, b, metric=METRIC[self.cost])
        return np.asarray(steps, dtype=np.int64).reshape(-1, 2)
