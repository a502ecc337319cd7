"""Every kernel is checked once per process, on a tiny case, against the exact DTW of :mod:`lfd.maths.dtw`.

numba loads a cached kernel when its index key matches (signature, CPU name and
features, hashes of the entry point's bytecode and closure, the source file's
stamp), and links the loaded machine code by symbol names alone. Neither proves
that the code computes what the source says now: in issue 19 two generated
functions had one name, and the cached ``cost=absolute`` kernel returned the
squared kernel's sums (up to 99 % off) in every later process, silently. A cache
copied between machines, or written by an edited ``_codegen.py`` (numba does not
track imported modules), can do the same.

So the first call of each kernel in a process (where it compiles or loads) runs
a 6 x 5 case and compares it with the reference, which takes well under a
millisecond. A kernel loaded from the cache that disagrees is compiled afresh,
which also replaces its cache entry, and a WARNING says so. A kernel that still
disagrees is refused with :class:`lfd.errors.StageUnavailableError`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np

from lfd.errors import StageUnavailableError
from lfd.maths import dtw as ref

log = logging.getLogger("lfd.numba")

Check = Callable[[Any], "str | None"]
"""Runs a kernel on the tiny case: ``None`` when it agrees with the reference, else what it got wrong."""

_RNG = np.random.default_rng(19)
A = _RNG.normal(size=(6, 7))
"""6 rows: one strip of 4 rows and 2 single rows of the lane kernel; 7 dimensions and 1 padding lane."""
B = _RNG.normal(size=(5, 7))


def pairs_check(cost: str) -> Check:
    """The check of a pairs kernel (:mod:`lfd_numba._lanes`) with local cost ``cost``."""

    def check(kernel: Any) -> str | None:
        from lfd_numba.stage import LANES, pack_lanes

        X, starts, stops = pack_lanes([A, B])
        out = np.empty((1, X.shape[0] * LANES))
        one = np.zeros(1, dtype=np.int64)
        kernel(X, starts, stops, one, one + 1, out)
        got = out[0, : A.shape[1]]
        # per dimension, no square root: what the kernel accumulates
        want = np.array([ref.optimal_cost(A[:, d : d + 1], B[:, d : d + 1], cost) for d in range(A.shape[1])])
        if np.allclose(got, want, rtol=1e-12, atol=1e-12):
            return None
        d = int(np.argmax(np.abs(got - want)))
        return f"dimension {d} of a 6 x 5 pair summed to {got[d]:.6g}, the exact DTW to {want[d]:.6g}"

    return check


def path_check(cost: str) -> Check:
    """The check of a warping-path kernel (:mod:`lfd_numba._path`) with local cost ``cost``."""

    def check(kernel: Any) -> str | None:
        p, total = kernel(A, np.ascontiguousarray(B.T))
        want_p, want_total = ref.path(A, B, cost), ref.optimal_cost(A, B, cost)
        if np.array_equal(p, want_p) and abs(total - want_total) <= 1e-12 * max(1.0, abs(want_total)):
            return None
        return (
            f"the 6 x 5 path had {len(p)} steps and cost {total:.6g}, "
            f"the exact DTW path {len(want_p)} steps and {want_total:.6g}"
        )

    return check


def loaded_from_cache(kernel: Any) -> bool:
    """Whether numba loaded any compiled signature of ``kernel`` from its disk cache in this process."""
    return sum(kernel.stats.cache_hits.values()) > 0


def trust(kernel: Any, check: Check) -> None:
    """First call of ``kernel`` in this process: run ``check``; recompile a wrong kernel from the cache.

    Call it where numba's settings for our kernels are in force
    (:func:`lfd_numba._codegen.vectorising_compiler`): the check's call is the
    one that compiles or loads the kernel, and so is a recompilation.

    Raises
    ------
    StageUnavailableError
        When the kernel disagrees with the reference even when freshly compiled.
    """
    error = check(kernel)
    if error is None:
        return
    name = kernel.__name__
    cache = kernel.stats.cache_path
    recompiled = loaded_from_cache(kernel)
    if recompiled:
        log.warning(
            "numba's disk cache in %s gave a wrong %s kernel (%s): compiling it afresh, which replaces its "
            "cache entry (a few seconds, once). A cache copied from another machine or written by another "
            "version of lfd_numba does this; if it happens again, delete that folder.",
            cache,
            name,
            error,
        )
        kernel.recompile()
        error = check(kernel)
        if error is None:
            return
    where = "loaded from numba's disk cache and compiled afresh" if recompiled else "compiled afresh"
    raise StageUnavailableError(
        f"dtw=numba cannot give exact DTW here: its {name} kernel, {where}, disagrees with the exact DTW "
        f"on a tiny check case ({error}). Expected the kernel to agree with lfd.maths.dtw to 1e-12. "
        f"Delete numba's cache folder {cache} (or point NUMBA_CACHE_DIR at an empty folder) and run again, "
        "or use another backend: dtw=dtaidistance."
    )
