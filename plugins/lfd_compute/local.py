"""``compute=local``: the distance matrices block by block on this machine."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import ClassVar

import numpy as np

from lfd.params import Interval
from lfd.stages import DTW, Compute
from lfd_compute.blocks import Block, as_series, block_distances, iter_blocks, place_block


class LocalCompute(Compute):
    """Memory-bounded blockwise ``dtw.pairwise(series)`` with progress reports.

    Only the upper triangle is computed, ``block_size`` series per block side,
    each block written straight into the preallocated (N, N, D) float64 output
    and mirrored. Memory is the inputs, the output and one block per thread.

    Parameters
    ----------
    block_size : int
        Series per block side. Smaller blocks mean finer progress and less
        temporary memory; larger blocks give a parallel backend more work per call.
    n_jobs : int
        Threads computing blocks at once. Keep 1 when the DTW backend already
        parallelises inside a call (numba ``prange``); more only helps backends
        that release the GIL but run single-threaded.
    """

    _parameter_constraints: ClassVar[dict[str, list]] = {
        "block_size": [Interval(int, 1, None)],
        "n_jobs": [Interval(int, 1, None)],
    }

    def __init__(self, block_size: int = 64, n_jobs: int = 1) -> None:
        self.block_size = block_size
        self.n_jobs = n_jobs

    def pairwise(
        self, dtw: DTW, series: Sequence[np.ndarray], progress: Callable[[int, int], None] | None = None
    ) -> np.ndarray:
        """Same result as ``dtw.pairwise(series)``.

        Parameters
        ----------
        dtw : lfd.stages.DTW
        series : list of ndarray, shape (n_i, D)
        progress : callable(done, total), optional
            Called after each block, in this thread.

        Returns
        -------
        ndarray, shape (N, N, D)
        """
        self.validate_params()
        arrays, dims = as_series(series)
        out = np.zeros((len(arrays), len(arrays), dims))
        blocks = iter_blocks(len(arrays), self.block_size)

        def run(bounds: Block) -> None:
            r0, r1, c0, c1 = bounds
            block = block_distances(dtw, arrays[r0:r1], arrays[c0:c1], diagonal=r0 == c0)
            place_block(out, bounds, block, dtw)  # blocks write disjoint regions: safe across threads

        if self.n_jobs == 1:
            for done, bounds in enumerate(blocks, 1):
                run(bounds)
                if progress is not None:
                    progress(done, len(blocks))
            return out
        with ThreadPoolExecutor(max_workers=self.n_jobs) as pool:
            futures = [pool.submit(run, bounds) for bounds in blocks]
            for done, future in enumerate(as_completed(futures), 1):
                future.result()  # re-raise a backend error here, in the caller's thread
                if progress is not None:
                    progress(done, len(blocks))
        return out
