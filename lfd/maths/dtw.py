"""Plain-numpy reference DTW: the executable form of the cost definition in :class:`lfd.stages.DTW`.

This module is the executable form of the cost definition in
:class:`lfd.stages.DTW`. It is deliberately simple (a Python double loop),
so it is only meant for small inputs: the tests compare every backend with it,
and a backend's documentation can point at it to say what "exact" means.

Cost definition, with ``c(u) = u**2`` (``"squared"``) or ``c(u) = |u|``
(``"absolute"``), steps (1, 0), (0, 1), (1, 1) and no window:

- per-dimension distance ``D_d(a, b) = min_W sum_{(i, j) in W} c(a[i, d] - b[j, d])``,
  square-rooted for ``"squared"``;
- multi-dimensional path: the ``W`` that minimises
  ``sum_{(i, j) in W} sum_d c(a[i, d] - b[j, d])``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfd.errors import DataError

__all__ = [
    "COSTS",
    "check_cost",
    "local_cost",
    "accumulated_cost",
    "optimal_cost",
    "distances",
    "pairwise_block",
    "path",
    "is_warping_path",
    "path_cost",
]

COSTS = ("squared", "absolute")


def check_cost(cost: str) -> None:
    """Raise :class:`DataError` for a cost name outside :data:`COSTS`."""
    if cost not in COSTS:
        raise DataError(
            f"Unknown DTW cost {cost!r}: expected one of {list(COSTS)}, received {cost!r}. "
            "Use cost='squared' or cost='absolute'."
        )


def local_cost(a: np.ndarray, b: np.ndarray, cost: str) -> np.ndarray:
    """``sum_d c(a[i, d] - b[j, d])``, shape (n, m), for ``a`` (n, D) and ``b`` (m, D)."""
    check_cost(cost)
    diff = a[:, None, :] - b[None, :, :]
    return (diff * diff if cost == "squared" else np.abs(diff)).sum(axis=2)


def accumulated_cost(local: np.ndarray) -> np.ndarray:
    """DTW dynamic programming over a local cost matrix.

    Parameters
    ----------
    local : ndarray, shape (n, m)

    Returns
    -------
    ndarray, shape (n + 1, m + 1)
        ``R[i + 1, j + 1]`` is the cheapest path from (0, 0) to (i, j);
        row 0 and column 0 are the boundary (``R[0, 0] = 0``, the rest ``inf``).
    """
    n, m = local.shape
    R = np.full((n + 1, m + 1), np.inf)
    R[0, 0] = 0.0
    for i in range(n):
        for j in range(m):
            R[i + 1, j + 1] = local[i, j] + min(R[i, j], R[i, j + 1], R[i + 1, j])
    return R


def optimal_cost(a: np.ndarray, b: np.ndarray, cost: str = "squared") -> float:
    """Total multi-dimensional cost of the optimal path (no square root)."""
    return float(accumulated_cost(local_cost(a, b, cost))[-1, -1])


def distances(a: np.ndarray, b: np.ndarray, cost: str = "squared") -> np.ndarray:
    """Per-dimension DTW distances ``D_d(a, b)``, shape (D,)."""
    out = np.array([optimal_cost(a[:, d : d + 1], b[:, d : d + 1], cost) for d in range(a.shape[1])])
    return np.sqrt(out) if cost == "squared" else out


def pairwise_block(rows: Sequence[np.ndarray], cols: Sequence[np.ndarray], cost: str = "squared") -> np.ndarray:
    """Per-dimension distances between all rows and columns, shape (R, C, D)."""
    return np.array([[distances(r, c, cost) for c in cols] for r in rows])


def path(a: np.ndarray, b: np.ndarray, cost: str = "squared") -> np.ndarray:
    """An optimal multi-dimensional warping path, shape (P, 2) int64, from (0, 0) to (n-1, m-1).

    On ties it prefers the diagonal step, then the step in ``a`` only, then in ``b`` only.
    """
    R = accumulated_cost(local_cost(a, b, cost))
    i, j = a.shape[0], b.shape[0]
    steps = [(i - 1, j - 1)]
    while (i, j) != (1, 1):
        moves = ((R[i - 1, j - 1], i - 1, j - 1), (R[i - 1, j], i - 1, j), (R[i, j - 1], i, j - 1))
        _, i, j = min(moves, key=lambda move: move[0])  # min keeps the first of equal costs
        steps.append((i - 1, j - 1))
    return np.array(steps[::-1], dtype=np.int64)


def is_warping_path(p: np.ndarray, n: int, m: int) -> bool:
    """True when ``p`` (P, 2) goes from (0, 0) to (n-1, m-1) with steps (1, 0), (0, 1), (1, 1)."""
    p = np.asarray(p)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
        return False
    if tuple(p[0]) != (0, 0) or tuple(p[-1]) != (n - 1, m - 1):
        return False
    steps = np.diff(p, axis=0)
    allowed = {(1, 0), (0, 1), (1, 1)}
    return all(tuple(s) in allowed for s in steps)


def path_cost(a: np.ndarray, b: np.ndarray, p: np.ndarray, cost: str = "squared") -> float:
    """Total multi-dimensional cost ``sum_{(i, j) in p} sum_d c(a[i, d] - b[j, d])`` of a path."""
    check_cost(cost)
    diff = a[p[:, 0]] - b[p[:, 1]]
    return float((diff * diff if cost == "squared" else np.abs(diff)).sum())
