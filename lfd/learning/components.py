"""``n_components="auto"``: a number of Gaussians that grows with the motion's strokes.

A GMR trajectory bends only where a Gaussian's slope changes, so it needs a few components for
every stretch along which the motion goes one way. :func:`motion_pieces` counts those
stretches: the mean of the demonstrations over time (binned on ``t``), and on each position
dimension its turning points (peaks and troughs, found with :func:`scipy.signal.find_peaks`)
whose prominence is at least :data:`PROMINENCE` of the largest position range (noise and
small wobbles do not count). The pieces are one more than the turning points of the dimension
that turns most.

:func:`auto_components` gives ``max(AUTO_MIN, PER_PIECE * pieces)`` (at most one component per
:data:`MIN_SAMPLES_PER_COMPONENT` samples):

- simple motions (every real set in ``../shared/data``: 1 to 5 pieces) keep ``AUTO_MIN = 20``,
  which reproduced held-out demonstrations better than the K of 4-10 that BIC chooses on them;
- a grating of 20 strokes (41 pieces) gets 123, where K = 20 smooths the strokes away.

Unlike BIC over a fixed range, the rule has no upper edge to stick to, and it costs one EM fit.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AUTO_MIN", "PER_PIECE", "PROMINENCE", "motion_pieces", "auto_components"]

AUTO_MIN = 20
PER_PIECE = 3
PROMINENCE = 0.05
MIN_SAMPLES_PER_COMPONENT = 10
_BINS = 1000


def motion_pieces(X: np.ndarray, position_dims: slice = slice(1, 4)) -> int:
    """The number of monotone stretches of the mean motion in ``X`` (n, D) = [t, positions, ...]."""
    from scipy.signal import find_peaks

    t = X[:, 0]
    positions = X[:, position_dims]
    if positions.shape[1] == 0 or np.ptp(t) <= 0:
        return 1
    bins = min(_BINS, len(t))
    edges = np.linspace(t.min(), t.max(), bins + 1)
    index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, bins - 1)
    counts = np.bincount(index, minlength=bins)
    filled = counts > 0
    mean = (
        np.stack(
            [np.bincount(index, weights=positions[:, d], minlength=bins)[filled] for d in range(positions.shape[1])],
            axis=1,
        )
        / counts[filled, None]
    )
    prominence = PROMINENCE * float(np.ptp(mean, axis=0).max())
    if prominence <= 0:
        return 1
    turns = [
        len(find_peaks(mean[:, d], prominence=prominence)[0]) + len(find_peaks(-mean[:, d], prominence=prominence)[0])
        for d in range(mean.shape[1])
    ]
    return 1 + max(turns)


def auto_components(X: np.ndarray) -> tuple[int, int]:
    """``(K, pieces)`` for ``X`` (n, D): ``max(AUTO_MIN, PER_PIECE * pieces)``, at most ``n / 10``, at least 1."""
    pieces = motion_pieces(X)
    k = max(AUTO_MIN, PER_PIECE * pieces)
    return max(1, min(k, X.shape[0] // MIN_SAMPLES_PER_COMPONENT)), pieces
