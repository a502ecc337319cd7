"""The per-dimension DTW kernel: 8 dimensions as vector lanes, strips of 4 rows, pairs in parallel.

For one pair of series ``a`` (n, 8) and ``b`` (m, 8) (the dimensions padded
with zero columns to 8 lanes), the 8 one-dimensional DTWs run in one pass: a
"cell" is a tuple of 8 floats, and the SLP vectoriser turns every tuple
operation into one vector instruction (512-bit on AVX-512, two 256-bit ones
on AVX2). A zero lane costs nothing: both series hold 0 there.

The dynamic programme ``R[i, j] = c(a_i - b_j) + min(R[i-1, j-1], R[i-1, j], R[i, j-1])``
is a chain of dependent min/add operations along each row. Four rows are
swept together (a strip): cell (i+1, j) needs (i, j) but not (i+1, j+1), so
the CPU works on four cells of a column at once while each waits for its
left neighbour. One buffer row ``buf`` (m + 1, 8) carries the strip's last row
to the next strip; everything else stays in registers.

Distances are exact (float64, same operations as :mod:`lfd.maths.dtw`);
the caller takes the square root for ``cost="squared"``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lfd_numba._codegen import prefer_wide_vectors

LANES = 8
STRIP = 4
INF = np.inf


# ----------------------------------------------------------------- one cell, 8 lanes at a time
@njit(inline="always")
def _load(x, r):
    return (x[r, 0], x[r, 1], x[r, 2], x[r, 3], x[r, 4], x[r, 5], x[r, 6], x[r, 7])


@njit(inline="always")
def _store(x, r, v):
    x[r, 0] = v[0]
    x[r, 1] = v[1]
    x[r, 2] = v[2]
    x[r, 3] = v[3]
    x[r, 4] = v[4]
    x[r, 5] = v[5]
    x[r, 6] = v[6]
    x[r, 7] = v[7]


@njit(inline="always")
def squared(x, y):
    d = x - y
    return d * d


@njit(inline="always")
def absolute(x, y):
    return abs(x - y)


@njit(inline="always")
def _cell(cost, a, b, diag, up, left):
    """``cost(a - b) + min(diag, up, left)`` lane by lane (min is one vminpd: no NaN can occur)."""
    return (
        cost(a[0], b[0]) + min(min(diag[0], up[0]), left[0]),
        cost(a[1], b[1]) + min(min(diag[1], up[1]), left[1]),
        cost(a[2], b[2]) + min(min(diag[2], up[2]), left[2]),
        cost(a[3], b[3]) + min(min(diag[3], up[3]), left[3]),
        cost(a[4], b[4]) + min(min(diag[4], up[4]), left[4]),
        cost(a[5], b[5]) + min(min(diag[5], up[5]), left[5]),
        cost(a[6], b[6]) + min(min(diag[6], up[6]), left[6]),
        cost(a[7], b[7]) + min(min(diag[7], up[7]), left[7]),
    )


# ----------------------------------------------------------------- one pair, one cost
@njit(inline="always")
def _pair(cost, a, b, buf):
    """Accumulated cost ``R[n, m]`` of the 8 lanes; ``buf`` is scratch of shape (>= m + 1, 8)."""
    n = a.shape[0]
    m = b.shape[0]
    inf8 = (INF, INF, INF, INF, INF, INF, INF, INF)
    _store(buf, 0, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))  # R[-1, -1] = 0: the path starts at (0, 0)
    for j in range(1, m + 1):
        _store(buf, j, inf8)
    i = 0
    while i + STRIP <= n:
        a0 = _load(a, i)
        a1 = _load(a, i + 1)
        a2 = _load(a, i + 2)
        a3 = _load(a, i + 3)
        l0 = inf8  # left neighbours: column -1 is the inf boundary
        l1 = inf8
        l2 = inf8
        l3 = inf8
        d0 = _load(buf, 0)
        for j in range(1, m + 1):
            bj = _load(b, j - 1)
            up = _load(buf, j)
            n0 = _cell(cost, a0, bj, d0, up, l0)
            n1 = _cell(cost, a1, bj, l0, n0, l1)
            n2 = _cell(cost, a2, bj, l1, n1, l2)
            n3 = _cell(cost, a3, bj, l2, n2, l3)
            _store(buf, j, n3)
            d0 = up
            l0 = n0
            l1 = n1
            l2 = n2
            l3 = n3
        _store(buf, 0, inf8)
        i += STRIP
    while i < n:  # the last n % 4 rows, one at a time
        a0 = _load(a, i)
        l0 = inf8
        d0 = _load(buf, 0)
        for j in range(1, m + 1):
            up = _load(buf, j)
            l0 = _cell(cost, a0, _load(b, j - 1), d0, up, l0)
            _store(buf, j, l0)
            d0 = up
        _store(buf, 0, inf8)
        i += 1
    return _load(buf, m)


# One named module-level function per cost, never a closure made by a factory:
# numba names a compiled function by module, qualified name and a counter that
# restarts in every process, and links cached libraries by those names alone
# (shared helpers are weak symbols, the first one loaded wins). Two closures of
# one factory got the same name in two processes, and the cached absolute kernel
# ran the squared kernel's pair function (issue 19).
#
# Each is its own function, not inlined into the parallel loop by numba: numba's
# IR inlining of this body and the parallel-loop analysis over the result took
# about two thirds of the first compilation (6 s of 8 on 2 cores), and LLVM
# inlines the call anyway. Being its own function, it is vectorised on its own,
# so it asks for 512-bit vectors itself. The cost is a compile-time constant
# (an argument would be a run-time function pointer, which numba cannot cache).
@njit
def pair_squared(a, b, buf):
    """The DTW of one pair with local cost ``(a - b)**2``: the 8 accumulated costs (see :func:`_pair`)."""
    prefer_wide_vectors()  # type: ignore[call-arg]  # numba passes an @intrinsic's typing context itself
    return _pair(squared, a, b, buf)


@njit
def pair_absolute(a, b, buf):
    """The DTW of one pair with local cost ``|a - b|``: the 8 accumulated costs (see :func:`_pair`)."""
    prefer_wide_vectors()  # type: ignore[call-arg]  # numba passes an @intrinsic's typing context itself
    return _pair(absolute, a, b, buf)


@njit(inline="always")
def _pairs(pair, X, starts, stops, pi, pj, groups, out):
    n_items = pi.shape[0] * groups
    longest = 0
    for k in range(starts.shape[0]):
        longest = max(longest, stops[k] - starts[k])
    for q in prange(n_items):
        p = q // groups
        g = q % groups
        buf = np.empty((longest + 1, LANES))
        a = X[g, starts[pi[p]] : stops[pi[p]]]
        b = X[g, starts[pj[p]] : stops[pj[p]]]
        r = pair(a, b, buf)
        for lane in range(LANES):
            out[p, g * LANES + lane] = r[lane]


# ----------------------------------------------------------------- the entry points (cached)
@njit(parallel=True, cache=True)
def pairs_squared(X, starts, stops, pi, pj, out):
    """Sum of squared differences along the optimal path, per lane, for pairs ``(pi[p], pj[p])``.

    Parameters
    ----------
    X : ndarray, shape (G, T, 8)
        All series stacked along T, dimensions in G groups of 8 lanes.
    starts, stops : ndarray, shape (N,), int64
        Series ``k`` is ``X[:, starts[k]:stops[k]]``.
    pi, pj : ndarray, shape (P,), int64
        The pairs.
    out : ndarray, shape (P, G * 8)
        Filled with the accumulated costs (no square root).
    """
    _pairs(pair_squared, X, starts, stops, pi, pj, X.shape[0], out)


@njit(parallel=True, cache=True)
def pairs_absolute(X, starts, stops, pi, pj, out):
    """As :func:`pairs_squared` with the absolute difference as local cost."""
    _pairs(pair_absolute, X, starts, stops, pi, pj, X.shape[0], out)


def uncached_copy(cost: str = "squared"):
    """A fresh copy of the pairs kernel of ``cost`` (``"squared"`` or ``"absolute"``), pair function included.

    Not cached: it compiles on its first call under the settings in force then
    (:data:`lfd_numba._codegen.WIDE_VECTORS`, :data:`~lfd_numba._codegen.SLP`,
    inside :func:`~lfd_numba._codegen.vectorising_compiler`), and
    ``inspect_asm()`` shows its machine code. For the benchmarks, the tests and
    the recompilation of a wrong cached kernel; ``njit(...)(pairs_squared.py_func)``
    would reuse the pair function already compiled. Its names
    (``uncached_copy.<locals>.uncached_pair``) are never in a cached library, so it
    cannot link to a cached kernel's code.
    """
    cost_function = squared if cost == "squared" else absolute

    @njit
    def uncached_pair(a, b, buf):
        prefer_wide_vectors()  # type: ignore[call-arg]  # numba passes an @intrinsic's typing context itself
        return _pair(cost_function, a, b, buf)

    @njit(parallel=True)
    def uncached_pairs(X, starts, stops, pi, pj, out):
        _pairs(uncached_pair, X, starts, stops, pi, pj, X.shape[0], out)

    return uncached_pairs
