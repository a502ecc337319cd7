"""The multi-dimensional warping path, in bounded memory: 2 bits per cell.

The forward pass keeps two rows of accumulated cost and, for every cell, which
neighbour its optimum came from (diagonal, up, left: 2 bits, 4 cells a byte).
Backtracking from (n-1, m-1) then needs nothing else. Memory is
``n * ceil(m / 4)`` bytes: 100 MB for two series of 20000 samples, where a full
float64 cost matrix would take 3.2 GB.

Ties prefer the diagonal, then up (a step in ``a`` only), then left, like
:func:`lfd.maths.dtw.path`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lfd_numba._lanes import absolute, squared

DIAG, UP, LEFT = 0, 1, 2


@njit(inline="always")
def _forward(cost, a, bT, dirs):
    n, n_dims = a.shape
    m = bT.shape[1]
    local = np.empty(m)
    prev = np.full(m + 1, np.inf)  # row i-1 of R, shifted by one: prev[j + 1] = R[i-1, j]
    cur = np.empty(m + 1)
    prev[0] = 0.0  # the path starts at (0, 0)
    for i in range(n):
        # the row of local costs first: a loop over j that LLVM vectorises
        local[:] = 0.0
        for d in range(n_dims):
            ad = a[i, d]
            for j in range(m):
                local[j] += cost(ad, bT[d, j])
        cur[0] = np.inf
        left = np.inf
        for j in range(m):
            best = prev[j]
            code = DIAG
            if prev[j + 1] < best:
                best = prev[j + 1]
                code = UP
            if left < best:
                best = left
                code = LEFT
            left = local[j] + best
            cur[j + 1] = left
            dirs[i, j >> 2] |= np.uint8(code << ((j & 3) * 2))
        prev, cur = cur, prev
    return prev[m]


@njit(inline="always")
def _backtrack(dirs, n, m):
    out = np.empty((n + m - 1, 2), dtype=np.int64)
    i = n - 1
    j = m - 1
    k = 0
    while True:
        out[k, 0] = i
        out[k, 1] = j
        k += 1
        if i == 0 and j == 0:
            break
        code = (dirs[i, j >> 2] >> ((j & 3) * 2)) & 3
        if code == DIAG:
            i -= 1
            j -= 1
        elif code == UP:
            i -= 1
        else:
            j -= 1
    return out[:k][::-1].copy()


@njit(inline="always")
def _path(cost, a, bT):
    n = a.shape[0]
    m = bT.shape[1]
    dirs = np.zeros((n, (m + 3) // 4), dtype=np.uint8)
    total = _forward(cost, a, bT, dirs)
    return _backtrack(dirs, n, m), total


@njit(cache=True)
def path_squared(a, bT):
    """Optimal path (P, 2) int64 and its total cost, local cost ``sum_d (a[i, d] - b[j, d])**2``.

    Parameters
    ----------
    a : ndarray, shape (n, D)
    bT : ndarray, shape (D, m)
        The second series transposed (contiguous along time).
    """
    return _path(squared, a, bT)


@njit(cache=True)
def path_absolute(a, bT):
    """As :func:`path_squared` with local cost ``sum_d |a[i, d] - b[j, d]|``."""
    return _path(absolute, a, bT)
