"""NumbaDTW: the fastest exact backend (see :mod:`lfd_numba._lanes` and :mod:`lfd_numba._path`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfd.checks import check_block, check_pair
from lfd.stages import DTW

LANES = 8


def pack_lanes(series: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack series along time with their dimensions padded to groups of 8 lanes.

    Parameters
    ----------
    series : list of ndarray, shape (n_k, D)

    Returns
    -------
    X : ndarray, shape (G, sum n_k, 8), G = ceil(D / 8); the padding lanes are 0
    starts, stops : ndarray, shape (N,), int64
        Series ``k`` is ``X[:, starts[k]:stops[k]]``.
    """
    lengths = np.array([len(s) for s in series], dtype=np.int64)
    stops = np.cumsum(lengths)
    starts = stops - lengths
    n_dims = series[0].shape[1]
    groups = -(-n_dims // LANES)
    flat = np.zeros((int(stops[-1]), groups * LANES))
    flat[:, :n_dims] = np.concatenate(series)
    X = np.ascontiguousarray(flat.reshape(-1, groups, LANES).transpose(1, 0, 2))
    return X, starts, stops


class NumbaDTW(DTW):
    """Exact DTW compiled with numba: all dimensions of a pair in one vectorised pass.

    Parameters
    ----------
    cost : {"squared", "absolute"}
        Local cost ``(a - b)**2`` (distances square-rooted) or ``|a - b|``;
        see :class:`lfd.stages.DTW`.

    Notes
    -----
    The kernels are cached on disk (numba ``cache=True``, next to this module or
    in numba's user cache): the first use of a kernel on a machine compiles it
    (a few seconds; only the kernels of the cost and the calls used), later
    processes load it. The benchmark
    ``python -m tests.bench.bench_dtw`` prints the speed on this machine.
    """

    def __init__(self, cost: str = "squared") -> None:
        self.cost = cost

    def pairwise_block(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> np.ndarray:
        """Per-dimension distances between every row and every column series.

        Parameters
        ----------
        rows : list of ndarray, shape (n_i, D)
        cols : list of ndarray, shape (m_j, D)
            When ``cols is rows``, only pairs i < j are computed (the result is symmetric).

        Returns
        -------
        ndarray, shape (R, C, D)
        """
        self.validate_params()
        rows, cols, symmetric, n_dims = check_block(rows, cols)
        R, C = len(rows), len(cols)
        if symmetric:
            pi, pj = (k.astype(np.int64) for k in np.triu_indices(R, 1))
            X, starts, stops = pack_lanes(rows)
        else:
            pi, pj = (k.ravel().astype(np.int64) for k in np.meshgrid(np.arange(R), R + np.arange(C), indexing="ij"))
            X, starts, stops = pack_lanes(list(rows) + list(cols))
        acc = self._pairs(X, starts, stops, pi, pj)[:, :n_dims]
        dist = np.sqrt(acc) if self.cost == "squared" else acc
        out = np.zeros((R, C, n_dims))
        if symmetric:
            out[pi, pj] = dist
            out[pj, pi] = dist
        else:
            out[pi, pj - R] = dist
        return out

    def path(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Optimal multi-dimensional warping path, shape (P, 2) int64, from (0, 0) to (n-1, m-1).

        Local cost ``sum_d c(a[i, d] - b[j, d])``. Memory: about ``n * m / 4`` bytes.
        """
        self.validate_params()
        a, b = check_pair(a, b)
        from lfd_numba import _codegen, _path, _selfcheck

        kernel = _path.path_squared if self.cost == "squared" else _path.path_absolute
        p, _ = _codegen.call(kernel, a, np.ascontiguousarray(b.T), check=_selfcheck.path_check(self.cost))
        return p

    def _pairs(
        self, X: np.ndarray, starts: np.ndarray, stops: np.ndarray, pi: np.ndarray, pj: np.ndarray
    ) -> np.ndarray:
        """Accumulated costs (P, G * 8) of the pairs ``(pi, pj)``; imports numba on first use."""
        from lfd_numba import _codegen, _lanes, _selfcheck

        kernel = _lanes.pairs_squared if self.cost == "squared" else _lanes.pairs_absolute
        out = np.empty((len(pi), X.shape[0] * LANES))
        if len(pi):
            _codegen.call(kernel, X, starts, stops, pi, pj, out, check=_selfcheck.pairs_check(self.cost))
        return out
