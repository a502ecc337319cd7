"""The demonstrations of one arm on one footing: each session's start offset removed, every one
matched to the reference by DTW, and a robust consensus (the per-sample median) to judge each
demonstration's shape against (:func:`align`).

Why: people's sessions start in different places (the carrot recordings: 23-35 cm apart), which
would otherwise swamp a few centimetres of detour; and the reference itself may hold the mistake,
so each demonstration, the reference included, is compared with the median of all of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfd.stages import DTW

__all__ = ["Aligned", "align", "to_ref", "to_own"]


@dataclass(frozen=True)
class Aligned:
    """One arm's demonstrations after :func:`align` (N demonstrations, the reference m samples long).

    Attributes
    ----------
    t : list of ndarray, shape (n_i,)
        Each demonstration's own time, from 0 (s).
    p : list of ndarray, shape (n_i, 3)
        Its positions, translated onto the reference (the offset removed), m.
    paths : list of ndarray, shape (P_i, 2)
        DTW path (reference index, own index) of each to the reference.
    consensus : ndarray, shape (m, 3)
        The per-sample median of the demonstrations on the reference's clock.
    deviation : list of ndarray, shape (n_i, 3)
        Each own sample minus the consensus at the reference samples matched to it, m.
    offsets : ndarray, shape (N, 3)
        The translation removed from each demonstration, m.
    reference : int
    """

    t: list[np.ndarray]
    p: list[np.ndarray]
    paths: list[np.ndarray]
    consensus: np.ndarray
    deviation: list[np.ndarray]
    offsets: np.ndarray
    reference: int


def to_ref(values: np.ndarray, path: np.ndarray, m: int) -> np.ndarray:
    """Per reference sample (m, ...): the mean of the own ``values`` (n, ...) matched to it along ``path``."""
    sums = np.zeros((m, *values.shape[1:]))
    np.add.at(sums, path[:, 0], values[path[:, 1]])
    counts = np.bincount(path[:, 0], minlength=m).reshape((m,) + (1,) * (values.ndim - 1))
    return sums / np.maximum(counts, 1)


def to_own(values: np.ndarray, path: np.ndarray, n: int) -> np.ndarray:
    """Per own sample (n, ...): the mean of the reference ``values`` (m, ...) matched to it along ``path``."""
    return to_ref(values, path[:, ::-1], n)


def align(t: Sequence[np.ndarray], positions: Sequence[np.ndarray], dtw: DTW, reference: int | None = None) -> Aligned:
    """Remove each demonstration's offset, match it to the reference, and build the consensus.

    Parameters
    ----------
    t : sequence of ndarray, shape (n_i,)
        Times (s).
    positions : sequence of ndarray, shape (n_i, 3)
        Positions (m).
    dtw : DTW
        Its ``path`` matches positions; its ``pairwise`` picks the reference when none is given.
    reference : int, optional
        The demonstration whose clock the consensus runs on (the selection's eq. 1-2 reference);
        by default the one with the smallest summed DTW distance to the others, offsets removed.

    Notes
    -----
    The offset is a translation: first the difference of the means, then twice the median of the
    matched differences along the DTW path (a median, so that a detour does not pull it).
    """
    p = [np.asarray(x, float)[:, :3] - np.asarray(x, float)[:, :3].mean(axis=0) for x in positions]
    raw_means = np.array([np.asarray(x, float)[:, :3].mean(axis=0) for x in positions])
    if reference is None:
        reference = int(np.argmin(np.asarray(dtw.pairwise(p)).sum(axis=(1, 2))))
    ref = p[reference]
    paths: list[np.ndarray] = []
    shift = np.zeros((len(p), 3))
    for i, x in enumerate(p):
        if i == reference:
            paths.append(np.column_stack([np.arange(len(x)), np.arange(len(x))]).astype(np.int64))
            continue
        for _ in range(2):
            path = np.asarray(dtw.path(ref, x), dtype=np.int64)
            step = np.median(x[path[:, 1]] - ref[path[:, 0]], axis=0)
            x = x - step
            shift[i] += step
        p[i] = x
        paths.append(np.asarray(dtw.path(ref, x), dtype=np.int64))
    m = len(ref)
    on_ref = np.stack([to_ref(x, path, m) for x, path in zip(p, paths)])
    consensus = np.median(on_ref, axis=0) if len(p) > 2 else on_ref.mean(axis=0)
    deviation = [x - to_own(consensus, path, len(x)) for x, path in zip(p, paths)]
    times = [np.asarray(ti, float) - float(ti[0]) for ti in t]
    offsets = raw_means + shift - raw_means[reference]
    return Aligned(times, p, paths, consensus, deviation, offsets, reference)
