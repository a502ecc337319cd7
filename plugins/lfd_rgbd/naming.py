"""Stable names for perceived objects: by where they stand and by their size.

Each frame's boxes are matched (Hungarian assignment, :func:`scipy.optimize.linear_sum_assignment`)
to the known objects: the configured ones (``perception.objects``, e.g. the cell's A, B, C) and
those named in earlier frames. The cost adds the distance on the table (in units of
``position_scale_m``) and the size difference (in units of ``size_scale_m``); a pair costing more
than ``gate`` is no match, and an unmatched box gets the next free ``object_<k>`` name, its
objects numbered in order of x, then y.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["assign_names"]


def assign_names(
    positions: np.ndarray,
    sizes: np.ndarray,
    known: dict[str, tuple[np.ndarray, np.ndarray]],
    *,
    position_scale_m: float = 0.1,
    size_scale_m: float = 0.02,
    gate: float = 3.0,
) -> list[str]:
    """A name for each box, (N,) positions (N, 2 or 3) and sizes (N, 3); ``known`` grows with new names."""
    n = len(positions)
    names: list[str | None] = [None] * n
    labels = list(known)
    if n and labels:
        kp = np.array([known[k][0][:2] for k in labels])
        ks = np.array([_footprint_key(known[k][1]) for k in labels])
        cost = np.linalg.norm(positions[:, None, :2] - kp[None], axis=2) / position_scale_m
        cost += np.linalg.norm(np.array([_footprint_key(s) for s in sizes])[:, None] - ks[None], axis=2) / size_scale_m
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols):
            if cost[r, c] <= gate:
                names[r] = labels[c]
    order: Sequence[int] = sorted(range(n), key=lambda i: (round(float(positions[i][0]), 2), float(positions[i][1])))
    k = 1
    for i in order:
        if names[i] is None:
            while f"object_{k}" in known:
                k += 1
            name = f"object_{k}"
            names[i] = name
            known[name] = (np.asarray(positions[i], dtype=float), np.asarray(sizes[i], dtype=float))
    return [str(name) for name in names]


def _footprint_key(size: np.ndarray) -> np.ndarray:
    """Size independent of which footprint side is called x: (long side, short side, height)."""
    size = np.asarray(size, dtype=float)
    return np.array([max(size[0], size[1]), min(size[0], size[1]), size[2]])
