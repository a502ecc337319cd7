"""DtaidistanceDTW: the DTW slot on top of dtaidistance's C library.

Conventions checked against :mod:`lfd.maths.dtw` (tests/dtw):

- per-dimension distances: ``dtw.distance_matrix_fast`` on the 1-D columns,
  one call per dimension. ``inner_dist="squared euclidean"`` (its default)
  returns ``sqrt(min sum (a - b)**2)``: our ``cost="squared"``.
  ``inner_dist="euclidean"`` is the absolute difference for 1-D series and
  returns the plain sum (no root): our ``cost="absolute"``.
  ``parallel=True`` is its OpenMP loop over pairs. For blocks, rows and columns
  are given as one list with ``block=((0, R), (R, R + C))``.
  ``use_pruning=True`` (its option, on by default here) abandons cells whose
  cost already exceeds the pair's Euclidean upper bound: the distances stay
  exact, and on similar demonstrations about half the cells are skipped (twice
  as fast on RoboTasks9 pouring). A pair the bound could not hold (never seen)
  would come back infinite and is recomputed without pruning.
- path, ``cost="squared"``: ``dtw.warping_path_fast(a, b, use_ndim=True)``
  (C; local cost ``sum_d (a_d - b_d)**2``). It holds the full (n+1, m+1) float64
  matrix: 3.2 GB for 20000 x 20000 samples.
- path, ``cost="absolute"``: dtaidistance's ``"euclidean"`` for n-dimensional
  series is the Euclidean norm ``sqrt(sum_d (a_d - b_d)**2)``, not our
  ``sum_d |a_d - b_d|``, so this path uses its pure-Python ``warping_path``
  with a custom inner distance: exact, but slow (about a second per million cells).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.checks import check_block, check_pair
from lfd.errors import StageUnavailableError
from lfd.stages import DTW

INNER_DIST = {"squared": "squared euclidean", "absolute": "euclidean"}


def _dtw_module() -> Any:
    """``dtaidistance.dtw``, with its C library, or a clear error."""
    try:
        from dtaidistance import dtw
    except ImportError as exc:
        raise StageUnavailableError(
            f"dtw=dtaidistance needs the dtaidistance package: expected it importable, received {exc!r}. "
            "Install it (pip install 'lfd[dtaidistance]') or choose dtw=numba."
        ) from exc
    if not dtw.try_import_c(verbose=False):
        raise StageUnavailableError(
            "dtw=dtaidistance needs dtaidistance's compiled C library: expected dtaidistance.dtw_cc, received "
            "an installation without it. Reinstall dtaidistance from a wheel "
            "(pip install --force-reinstall dtaidistance) or choose dtw=numba."
        )
    return dtw


class DtaidistanceDTW(DTW):
    """DTW with dtaidistance's C library (see the module docstring for the conventions).

    Parameters
    ----------
    cost : {"squared", "absolute"}
        Local cost, see :class:`lfd.stages.DTW`.
    parallel : bool
        dtaidistance's OpenMP parallel loop over pairs.
    use_pruning : bool
        dtaidistance's exact pruning by the Euclidean upper bound (see the module docstring).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **DTW._parameter_constraints,  # cost, declared once for every backend
        "parallel": [bool],
        "use_pruning": [bool],
    }

    def __init__(self, cost: str = "squared", parallel: bool = True, use_pruning: bool = True) -> None:
        self.cost = cost
        self.parallel = parallel
        self.use_pruning = use_pruning

    def pairwise_block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        """Per-dimension distances, shape (R, C, D); pairs i < j only when ``cols is rows``."""
        self.validate_params()
        rows, cols, symmetric, n_dims = check_block(rows, cols)
        dtw = _dtw_module()
        R, C = len(rows), len(cols)
        both = rows if symmetric else rows + cols
        block = None if symmetric else ((0, R), (R, R + C))
        out = np.empty((R, C, n_dims))
        for d in range(n_dims):
            columns = [np.ascontiguousarray(s[:, d]) for s in both]
            if len(columns) == 1:  # dtaidistance wants at least two series
                out[:, :, d] = 0.0
                continue
            options = {"block": block, "parallel": self.parallel, "inner_dist": INNER_DIST[self.cost]}
            full = dtw.distance_matrix_fast(columns, use_pruning=self.use_pruning, **options)
            if (
                self.use_pruning
                and not np.isfinite(full[np.triu_indices_from(full, 1)] if symmetric else full[:R, R:]).all()
            ):
                full = dtw.distance_matrix_fast(columns, use_pruning=False, **options)
            out[:, :, d] = full if symmetric else full[:R, R:]
        return out

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Optimal multi-dimensional warping path, shape (P, 2) int64."""
        self.validate_params()
        a, b = check_pair(a, b)
        dtw = _dtw_module()
        if self.cost == "squared" and a.shape[1] == 1:  # its n-dimensional C path refuses (n, 1) buffers
            steps = dtw.warping_path_fast(np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(b[:, 0]))
        elif self.cost == "squared":
            steps = dtw.warping_path_fast(a, b, use_ndim=True)
        else:
            steps = dtw.warping_path(a, b, use_ndim=True, use_c=False, inner_dist=_sum_of_absolute())
        return np.asarray(steps, dtype=np.int64).reshape(-1, 2)


@functools.lru_cache(maxsize=1)
def _sum_of_absolute() -> type:
    """dtaidistance inner distance ``sum_d |x_d - y_d|`` (built on first use: dtaidistance is imported lazily)."""
    from dtaidistance.innerdistance import CustomInnerDist

    class SumOfAbsolute(CustomInnerDist):
        @staticmethod
        def inner_dist(x: np.ndarray, y: np.ndarray) -> float:
            return float(np.abs(x - y).sum())

        @staticmethod
        def inner_dists(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
            return np.abs(xs - ys).sum(axis=1)

        @staticmethod
        def result(x: Any) -> Any:
            return x

        @staticmethod
        def inner_val(x: Any) -> Any:
            return x

    return SumOfAbsolute
