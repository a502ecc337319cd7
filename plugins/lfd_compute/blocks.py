"""The (N, N, D) distance matrices as a set of blocks over their upper triangle.

DTW distances are symmetric, so only the blocks on and above the diagonal are
computed; each off-diagonal block is mirrored into the lower triangle. A block
is ``(r0, r1, c0, c1)``: rows ``r0:r1`` against columns ``c0:c1``.

The same blocks can be *reduced* instead of stored: :func:`blockwise_similarity`
computes the paper's similarity vector (eq. 1-2) while holding only one block,
which shows that neither the matrix nor its sum needs all pairs at once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from lfd.errors import DataError, ParameterError, PluginError
from lfd.stages import DTW

Block = tuple[int, int, int, int]


def iter_blocks(n: int, block_size: int) -> list[Block]:
    """The blocks that cover the upper triangle (diagonal included) of an (n, n) matrix.

    Parameters
    ----------
    n : int
        Number of series.
    block_size : int
        Series per block side; the last block of a row or column may be smaller.

    Returns
    -------
    list of (r0, r1, c0, c1)
        Row-major order, ``c0 >= r0``. Every pair ``(i, j)`` with ``i <= j``
        lies in exactly one block.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ParameterError(f"iter_blocks needs the number of series as an int >= 0. Got n={n!r} instead.")
    if isinstance(block_size, bool) or not isinstance(block_size, (int, np.integer)) or block_size < 1:
        raise ParameterError(
            f"iter_blocks needs block_size as an int >= 1 (series per block side). Got {block_size!r} instead."
        )
    starts = range(0, int(n), int(block_size))
    return [(r0, min(r0 + block_size, n), c0, min(c0 + block_size, n)) for r0 in starts for c0 in starts if c0 >= r0]


def as_series(series: Sequence[np.ndarray]) -> tuple[list[np.ndarray], int]:
    """Check ``series`` (list of (n_i, D)) and return them as float64 arrays with their D."""
    arrays = [np.asarray(s, dtype=np.float64) for s in series]
    if not arrays:
        raise DataError(
            "compute.pairwise received no series: expected at least one (n_i, D) array, "
            "received an empty list. Load some demonstrations first."
        )
    for i, a in enumerate(arrays):
        if a.ndim != 2 or a.shape[0] == 0:
            raise DataError(
                f"compute.pairwise received series {i} of shape {a.shape}: expected a 2-D "
                "(n_i, D) array with n_i >= 1. Pass one row per sample, one column per dimension."
            )
        if a.shape[1] != arrays[0].shape[1]:
            raise DataError(
                f"compute.pairwise received series with different numbers of dimensions: "
                f"expected the same D for every series, received D={arrays[0].shape[1]} for "
                f"series 0 and D={a.shape[1]} for series {i}. Pass the same columns for every series."
            )
    return arrays, int(arrays[0].shape[1])


def block_distances(dtw: DTW, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray], diagonal: bool) -> np.ndarray:
    """Distances of one block, (R, C, D).

    A diagonal block (``rows`` is ``cols``) goes through ``dtw.pairwise`` so that
    a backend can exploit the symmetry; the others through ``dtw.pairwise_block``.
    This is also the task that :class:`lfd_compute.cluster.DaskCompute` ships to workers.
    """
    return dtw.pairwise(rows) if diagonal else dtw.pairwise_block(rows, cols)


def place_block(out: np.ndarray, bounds: Block, block: np.ndarray, dtw: DTW) -> None:
    """Write ``block`` into ``out`` (N, N, D) at ``bounds`` and mirror it below the diagonal."""
    r0, r1, c0, c1 = bounds
    want = (r1 - r0, c1 - c0, out.shape[2])
    block = np.asarray(block)
    if block.shape != want:
        raise PluginError(
            f"DTW backend {type(dtw).__name__} returned a block of shape {block.shape} for rows {r0}:{r1} "
            f"and columns {c0}:{c1}: expected {want} (rows, columns, dimensions). "
            "Fix its pairwise_block()/pairwise() so that they return (R, C, D) per-dimension distances."
        )
    out[r0:r1, c0:c1] = block
    if r0 != c0:
        out[c0:c1, r0:r1] = block.transpose(1, 0, 2)


def partial_similarity(block: np.ndarray, rows: bool = True, dims: Sequence[int] | None = None) -> np.ndarray:
    """One block's share of the similarity vector, paper eq. 1-2.

    Parameters
    ----------
    block : ndarray, shape (R, C, D)
        Per-dimension distances between R row series and C column series.
    rows : bool
        True: the share of the row series, ``sum_j sum_d block[i, j, d]``, shape (R,).
        False: the share of the column series (the mirrored block), shape (C,).
    dims : sequence of int, optional
        Dimensions summed in eq. 2 (default all; ``[0, 1, 2]`` for position only).

    Returns
    -------
    ndarray, shape (R,) or (C,)
    """
    block = np.asarray(block, dtype=np.float64)
    if block.ndim != 3:
        raise DataError(
            f"partial_similarity received a block of shape {block.shape}: expected (R, C, D). "
            "Pass one block of the per-dimension distance matrices."
        )
    picked = block if dims is None else block[:, :, list(dims)]
    return picked.sum(axis=(1, 2) if rows else (0, 2))


def blockwise_similarity(
    dtw: DTW,
    series: Sequence[np.ndarray],
    block_size: int = 64,
    dims: Sequence[int] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> np.ndarray:
    """The similarity vector (N,) without ever holding the (N, N, D) matrices.

    Equal to ``distances[:, :, dims].sum(axis=(1, 2))`` of the full matrices;
    memory is the inputs, one block and N numbers.
    """
    arrays, _ = as_series(series)
    similarity = np.zeros(len(arrays))
    blocks = iter_blocks(len(arrays), block_size)
    for done, (r0, r1, c0, c1) in enumerate(blocks, 1):
        block = block_distances(dtw, arrays[r0:r1], arrays[c0:c1], diagonal=r0 == c0)
        similarity[r0:r1] += partial_similarity(block, True, dims)
        if r0 != c0:  # the mirrored block below the diagonal
            similarity[c0:c1] += partial_similarity(block, False, dims)
        if progress is not None:
            progress(done, len(blocks))
    return similarity
