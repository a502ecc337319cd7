"""The paper's automatic selection of the most similar demonstrations (eq. 1-2).

``similarity(i) = sum_j DTW7D(i, j)`` with ``DTW7D(i, j) = sum_d DTW_d(i, j)``;
the reference is ``argmin similarity``; its partner is
``argmin_{j != r} DTW7D(r, j)``. The pair is then aligned with the
multi-dimensional DTW path and put on a common time base.

Beyond the paper, ``k`` keeps the ``k`` most similar demonstrations (``k=2``, the
default, is the paper's pair; ``k="all"`` every one; ``k="auto"`` those whose distance to
the reference is no outlier among the others', :func:`agreeing`): the partners are the
nearest to the reference by ``DTW7D``, each DTW-aligned to the reference, and all are put on
one common path (:func:`star_path`) that keeps every sample of each of them, so that no
aligned demonstration moves faster than it did.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError, PluginError
from lfd.params import Interval, Options
from lfd.stages import DTW, Selector
from lfd.types import Selection

DIMENSIONS = {"all": (0, 1, 2, 3, 4, 5, 6), "position": (0, 1, 2)}
#: ``k=auto`` keeps a partner within ``median + AUTO_SPREAD * spread`` of the distances to the reference
AUTO_SPREAD = 3.0
#: the spread is at least this share of the median distance
AUTO_FLOOR = 0.25
MAD_TO_SD = 1.4826


def similarity_vector(distances: np.ndarray, dims: Sequence[int]) -> np.ndarray:
    """Eq. 1-2: row sums of the summed per-dimension distances.

    Works on any block of rows ``(R, N, D)`` as well as on the full matrix, so
    a distributed computation can reduce each block as soon as it is done.

    Returns
    -------
    ndarray, shape (R,)
    """
    return distances[:, :, list(dims)].sum(axis=2).sum(axis=1)


def align_on_path(
    a: np.ndarray, b: np.ndarray, path: np.ndarray, t_a: np.ndarray, t_b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Warp two series along a DTW path onto a common time base.

    The common clock is the mean of the two demonstrations' own clocks along the path
    (:func:`mean_clock`): it runs from 0 to the mean of the two durations, so the learned
    trajectory lasts as long as a typical demonstration and keeps its average pace.

    Returns
    -------
    aligned : ndarray, shape (2, P, D)
    t : ndarray, shape (P,)
    """
    aligned = np.stack([a[path[:, 0]], b[path[:, 1]]])
    return aligned, mean_clock([t_a[path[:, 0]] - t_a[0], t_b[path[:, 1]] - t_b[0]])


def mean_clock(clocks: Sequence[np.ndarray]) -> np.ndarray:
    """The common time base of aligned demonstrations: the mean of their own clocks along the path.

    Each of ``clocks`` (P,) is one demonstration's time, from 0, at each step of the warping path.
    Their mean runs from 0 to the mean duration and follows the demonstrations' average pace
    (a uniform clock along the path would stretch every wait of either demonstration to a full
    step). It is made strictly increasing by the smallest steps (1e-9 of the duration), as GMR's
    input must be: a path step on which every demonstration stands still would otherwise repeat a time.

    Returns
    -------
    ndarray, shape (P,)
    """
    t = np.mean(np.stack(clocks), axis=0)
    step = 1e-9 * max(float(t[-1]), 1e-9)
    return np.maximum.accumulate(t) + step * np.arange(len(t))


def agreeing(to_reference: np.ndarray, spread: float = AUTO_SPREAD, floor: float = AUTO_FLOOR) -> list[int]:
    """``selector.k=auto``: the partners whose distance to the reference is not an outlier among theirs.

    ``to_reference`` (N,) holds ``DTW7D(r, j)``, ``inf`` at the reference. A partner is kept when
    its distance is at most ``median + spread * s``, with ``s`` the distances' robust spread
    (1.4826 MAD, the standard deviation of normal data), but at least ``floor`` times the median,
    so that demonstrations that agree closely (a tiny MAD) are not cut apart. The nearest partner
    is always kept (at least 2 demonstrations). Nearest first.
    """
    order = [int(j) for j in np.argsort(to_reference, kind="stable") if np.isfinite(to_reference[j])]
    d = to_reference[order]
    median = float(np.median(d))
    scale = max(MAD_TO_SD * float(np.median(np.abs(d - median))), floor * median)
    limit = median + spread * scale
    return [j for i, j in enumerate(order) if i == 0 or to_reference[j] <= limit]


def star_path(paths: Sequence[np.ndarray]) -> np.ndarray:
    """One warping path through the reference and every partner, from their DTW paths to the reference.

    ``paths[d]`` (P_d, 2) pairs the reference's samples with partner ``d``'s. At each reference
    sample ``i``, partner ``d``'s path takes ``c_d(i)`` steps (its samples matched to ``i``); the
    common path takes ``max_d c_d(i)`` steps there, and each partner's run of samples is spread over
    them (a sample repeats where that partner has fewer). Every partner thus keeps every one of its
    samples, in order, and advances by at most one sample per step: the aligned series move no
    faster than the demonstrations did, and their mean clock has no gap. With one partner it is
    that partner's path itself (the paper's pair).

    Returns
    -------
    ndarray of int, shape (P, 1 + len(paths))
        The reference's index, then each partner's, at every step.
    """
    n = int(paths[0][-1, 0]) + 1
    counts = np.stack([np.bincount(p[:, 0], minlength=n) for p in paths])  # (k - 1, n) steps at each sample
    steps = counts.max(axis=0)  # (n,)
    ref = np.repeat(np.arange(n), steps)
    # position of each common step within its reference sample's run: 0 .. steps[i] - 1
    within = np.arange(len(ref)) - np.repeat(np.cumsum(steps) - steps, steps)
    columns = [ref]
    for p, c in zip(paths, counts):
        first = np.cumsum(c) - c  # where each reference sample's run starts in p
        columns.append(p[first[ref] + within * c[ref] // steps[ref], 1])
    return np.stack(columns, axis=1).astype(np.int64)


class PaperSelector(Selector):
    """Select the reference demonstration and its most similar partner.

    Parameters
    ----------
    dims : {"all", "position"}
        ``"all"`` sums the seven pose dimensions (the paper's extension);
        ``"position"`` sums only x, y, z (the original method it extends), so
        the two can be compared.
    k : int >= 2, "all" or "auto"
        How many demonstrations to keep: the reference and its ``k - 1`` nearest (the paper: 2),
        every one, or (``"auto"``) those that agree with the reference (:func:`agreeing`).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "dims": [Options(tuple(DIMENSIONS))],
        "k": [Interval(int, 2, None), "all", "auto"],
    }

    def __init__(self, dims: str = "all", k: int | str = 2) -> None:
        self.dims = dims
        self.k = k

    def select(
        self, series: Sequence[np.ndarray], times: Sequence[np.ndarray], distances: np.ndarray, dtw: DTW
    ) -> Selection:
        """Eq. 1-2 on ``distances`` (N, N, 7), then align the pair with ``dtw.path``.

        Parameters
        ----------
        series : list of ndarray, shape (n_i, 7)
            Poses, quaternions already sign-continuous and in one hemisphere.
        times : list of ndarray, shape (n_i,)
        distances : ndarray, shape (N, N, 7)
        dtw : DTW
        """
        n = len(series)
        if n < 2 or distances.shape[:2] != (n, n):
            raise DataError(
                f"PaperSelector needs at least two series and an (N, N, 7) distance matrix for them: "
                f"received {n} series and distances of shape {distances.shape}. "
                "Record at least two demonstrations of the arm."
            )
        dims = DIMENSIONS[self.dims]
        similarity = similarity_vector(distances, dims)
        reference = int(np.argmin(similarity))
        to_reference = distances[reference][:, list(dims)].sum(axis=1)
        to_reference[reference] = np.inf
        if self.k == "auto":
            partners = agreeing(to_reference)
        else:
            k = n if self.k == "all" else min(int(self.k), n)
            partners = [int(j) for j in np.argsort(to_reference, kind="stable")[: k - 1]]
        a = series[reference]
        paths = [
            _checked_path(dtw.path(a[:, list(dims)], series[j][:, list(dims)]), len(a), len(series[j]), dtw)
            for j in partners
        ]
        common = star_path(paths)  # (P, k): the reference's index, then each partner's
        order = [reference, *partners]
        aligned = np.stack([series[d][common[:, c]] for c, d in enumerate(order)])
        t = mean_clock([times[d][common[:, c]] - times[d][0] for c, d in enumerate(order)])
        return Selection(
            distances=distances,
            similarity=similarity,
            reference=reference,
            partners=tuple(partners),
            path=common[:, :2],
            aligned=aligned,
            t=t,
            dims=dims,
        )


def _checked_path(path: np.ndarray, n: int, m: int, dtw: DTW) -> np.ndarray:
    """``dtw.path``'s answer, refused unless it is a warping path from (0, 0) to (n - 1, m - 1) in unit steps."""
    p = np.asarray(path)
    steps = np.diff(p, axis=0) if p.ndim == 2 and len(p) else np.zeros((0, 2))
    ok = (
        p.ndim == 2
        and p.shape[1:] == (2,)
        and len(p) >= 1
        and p.dtype.kind in "iu"
        and p[0].tolist() == [0, 0]
        and p[-1].tolist() == [n - 1, m - 1]
        and bool(np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(axis=1) >= 1))
    )
    if not ok:
        raise PluginError(
            f"DTW backend {type(dtw).__name__} returned a path of shape {p.shape} and dtype {p.dtype} for series of "
            f"{n} and {m} samples: expected (P, 2) integer index pairs from (0, 0) to ({n - 1}, {m - 1}) in steps "
            "(1, 0), (0, 1) or (1, 1). Fix its path(), or choose another backend (dtw=numba)."
        )
    return p
