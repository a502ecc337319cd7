"""``n_components="auto"``: a number of Gaussians that grows with the motion's strokes.

A GMR trajectory bends only where a Gaussian's slope changes, so it needs a few components for
every stretch along which the motion goes one way. :func:`motion_pieces` counts those
stretches: the mean of the demonstrations over time (binned on ``t``), and on each position
dimension its turning points (:func:`turns`: reversals that undo at least :data:`PROMINENCE`
of the largest position range, so that noise and small wobbles do not count). The pieces are
one more than the turning points of the dimension that turns most.

:func:`auto_components` gives ``max(AUTO_MIN, PER_PIECE * pieces)`` (at most one component per
:data:`MIN_SAMPLES_PER_COMPONENT` samples):

- simple motions (every real set in ``../shared/data``: 1 to 5 pieces) keep ``AUTO_MIN = 20``,
  which reproduced held-out demonstrations better than the K of 4-10 that BIC chooses on them;
- a grating of 20 strokes (41 pieces) gets 123, where K = 20 smooths the strokes away.

Unlike BIC over a fixed range, the rule has no upper edge to stick to, and it costs one EM fit.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AUTO_MIN", "PER_PIECE", "PROMINENCE", "turns", "motion_pieces", "auto_components"]

AUTO_MIN = 20
PER_PIECE = 3
PROMINENCE = 0.05
MIN_SAMPLES_PER_COMPONENT = 10
_BINS = 1000


def turns(y: np.ndarray, height: float) -> int:
    """Reversals of ``y`` (m,) that each undo at least ``height`` of the way since the last extreme."""
    lo = hi = extreme = float(y[0])
    direction, count = 0, 0
    for v in y.tolist():
        if direction == 0:  # no move of ``height`` yet: which way the motion starts
            lo, hi = min(lo, v), max(hi, v)
            if v - lo >= height or hi - v >= height:
                direction, extreme = (1 if v - lo >= height else -1), v
        elif (v - extreme) * direction > 0:
            extreme = v
        elif abs(v - extreme) >= height:
            count += 1
            direction, extreme = -direction, v
    return count


def motion_pieces(X: np.ndarray, position_dims: slice = slice(1, 4)) -> int:
    """The number of monotone stretches of the mean motion in ``X`` (n, D) = [t, positions, ...]."""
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
    height = PROMINENCE * float(np.ptp(mean, axis=0).max())
    if height <= 0:
        return 1
    return 1 + max(turns(mean[:, d], height) for d in range(mean.shape[1]))


def auto_components(X: np.ndarray) -> tuple[int, int]:
    """``(K, pieces)`` for ``X`` (n, D): ``max(AUTO_MIN, PER_PIECE * pieces)``, at most ``n / 10``, at least 1."""
    pieces = motion_pieces(X)
    k = max(AUTO_MIN, PER_PIECE * pieces)
    return max(1, min(k, X.shape[0] // MIN_SAMPLES_PER_COMPONENT)), pieces
