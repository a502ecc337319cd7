"""The paper's automatic selection of the most similar demonstrations (eq. 1-2).

``similarity(i) = sum_j DTW7D(i, j)`` with ``DTW7D(i, j) = sum_d DTW_d(i, j)``;
the reference is ``argmin similarity``; its partner is
``argmin_{j != r} DTW7D(r, j)``. The pair is then aligned with the
multi-dimensional DTW path and put on a common time base.

Beyond the paper, ``k`` keeps the ``k`` most similar demonstrations (``k=2``, the
default, is the paper's pair; ``k="all"`` every one): the partners are the ``k - 1``
nearest to the reference by ``DTW7D``, each DTW-aligned to the reference, and all are
put on the reference-partner path's time base (each further partner at the mean of
its samples matched to the reference sample of each path step).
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


class PaperSelector(Selector):
    """Select the reference demonstration and its most similar partner.

    Parameters
    ----------
    dims : {"all", "position"}
        ``"all"`` sums the seven pose dimensions (the paper's extension);
        ``"position"`` sums only x, y, z (the original method it extends), so
        the two can be compared.
    k : int >= 2 or "all"
        How many demonstrations to keep: the reference and its ``k - 1`` nearest (the paper: 2).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "dims": [Options(tuple(DIMENSIONS))],
        "k": [Interval(int, 2, None), "all"],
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
        k = n if self.k == "all" else min(int(self.k), n)
        partners = [int(j) for j in np.argsort(to_reference, kind="stable")[: k - 1]]
        partner = partners[0]
        a, b = series[reference], series[partner]
        path = _checked_path(dtw.path(a[:, list(dims)], b[:, list(dims)]), len(a), len(b), dtw)
        aligned, t = align_on_path(a, b, path, times[reference], times[partner])
        if len(partners) > 1:
            more = [self._on_path(a, series[j], times[j], path, dims, dtw) for j in partners[1:]]
            aligned = np.concatenate([aligned, np.stack([poses for poses, _ in more])])
            own = [times[reference][path[:, 0]] - times[reference][0], times[partner][path[:, 1]] - times[partner][0]]
            t = mean_clock(own + [clock for _, clock in more])
        return Selection(
            distances=distances,
            similarity=similarity,
            reference=reference,
            partners=tuple(partners),
            path=path,
            aligned=aligned,
            t=t,
            dims=dims,
        )

    @staticmethod
    def _on_path(
        reference: np.ndarray,
        other: np.ndarray,
        t_other: np.ndarray,
        path: np.ndarray,
        dims: Sequence[int],
        dtw: DTW,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``other`` (m, 7) aligned to the reference by its own DTW path, at the reference indices of ``path``.

        Returns its poses (P, 7) and its own clock (P,), from 0: at each reference sample, the mean of the
        samples (and of their times) that its path matches to it.
        """
        own = _checked_path(dtw.path(reference[:, list(dims)], other[:, list(dims)]), len(reference), len(other), dtw)
        sums = np.zeros((len(reference), other.shape[1] + 1))
        np.add.at(sums, own[:, 0], np.column_stack([other[own[:, 1]], t_other[own[:, 1]] - t_other[0]]))
        counts = np.bincount(own[:, 0], minlength=len(reference))[:, None]
        matched = sums / np.maximum(counts, 1)
        matched[:, 3:7] /= np.linalg.norm(matched[:, 3:7], axis=1, keepdims=True)
        return matched[path[:, 0], :7], matched[path[:, 0], 7]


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
