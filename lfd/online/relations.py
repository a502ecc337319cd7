"""Which box stands on or beside which: the relation graph that matching compares.

A task is recognised by its objects' sizes and how they stand to each other,
not by where they stand: a scene moved and turned as a whole (a rigid move on
the table) has the same graph. Relations are computed from the boxes' centres
(3,) and sizes (3,) only (a task stores no yaw for its objects), so each test
uses the footprint's inscribed radius, half its smaller side, whatever the yaw:

- ``i`` is **on** ``j`` when ``i``'s bottom is within ``height_tolerance_m``
  of ``j``'s top and ``i``'s centre lies within ``j``'s inscribed radius;
- ``i`` is **beside** ``j`` when both bottoms are level (same tolerance) and
  the gap between their inscribed circles is at most ``BESIDE_GAP_M``;
- otherwise nothing (both stand apart, each on the table or on another box).

Perception noise must not flip a relation at its threshold: a relation of the
demonstrations is kept in the scene while it holds within ``BAND_M`` beyond the
thresholds, and the scene gains a relation only where it holds ``BAND_M``
within them (hysteresis).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["HEIGHT_TOLERANCE_M", "BESIDE_GAP_M", "BAND_M", "relations", "relation_differences", "rigid_fit"]

HEIGHT_TOLERANCE_M = 0.015
#: two level boxes closer than this (between inscribed circles, m) stand beside each other
BESIDE_GAP_M = 0.02
#: the hysteresis band (m) on every threshold (see the module docstring)
BAND_M = 0.01


def relations(centres: np.ndarray, sizes: np.ndarray, slack_m: float = 0.0) -> dict[tuple[int, int], str]:
    """The relation graph of boxes with ``centres`` (n, 3) and ``sizes`` (n, 3): ``{(i, j): "on" | "beside"}``.

    ``(i, j): "on"`` says box i stands on box j; "beside" is stored once, with
    ``i < j``. ``slack_m`` widens (> 0) or narrows (< 0) every threshold.
    """
    c, s = np.asarray(centres, float).reshape(-1, 3), np.asarray(sizes, float).reshape(-1, 3)
    bottom, top = c[:, 2] - s[:, 2] / 2.0, c[:, 2] + s[:, 2] / 2.0
    radius = s[:, :2].min(axis=1) / 2.0
    tol = HEIGHT_TOLERANCE_M + slack_m
    d = np.linalg.norm(c[:, None, :2] - c[None, :, :2], axis=-1)  # (n, n) horizontal centre distances
    off = ~np.eye(len(c), dtype=bool)
    on = off & (np.abs(bottom[:, None] - top[None, :]) <= tol) & (d <= radius[None, :] + slack_m)
    gap = d - radius[:, None] - radius[None, :]
    level = np.abs(bottom[:, None] - bottom[None, :]) <= tol
    beside = np.triu(off & level & (gap <= BESIDE_GAP_M + slack_m) & ~on & ~on.T)
    out = {(int(i), int(j)): "on" for i, j in zip(*np.nonzero(on))}
    out.update({(int(i), int(j)): "beside" for i, j in zip(*np.nonzero(beside))})
    return out


def relation_differences(
    demo_centres: np.ndarray,
    demo_sizes: np.ndarray,
    scene_centres: np.ndarray,
    scene_sizes: np.ndarray,
    names: Sequence[str],
    scene_names: Sequence[str],
) -> list[str]:
    """What differs between the demonstrations' relation graph and the scene's, pair by pair (empty: the same).

    Row k of the demo arrays (n, 3) is the task object ``names[k]``; row k of
    the scene arrays (n, 3) the scene object ``scene_names[k]`` assigned to it.
    """
    demo = relations(demo_centres, demo_sizes)
    keeps = relations(scene_centres, scene_sizes, slack_m=BAND_M)  # a demonstrated relation survives noise
    gains = relations(scene_centres, scene_sizes, slack_m=-BAND_M)  # a new one must be clear
    out = []
    for pair in sorted(set(demo) | set(gains)):
        was, now = demo.get(pair), (keeps if pair in demo else gains).get(pair)
        if was == now:
            continue
        i, j = pair
        out.append(
            f"in the demonstrations {names[i]} {_words(was)} {names[j]}, in the scene "
            f"{scene_names[i]!r} {_words(now)} {scene_names[j]!r}"
        )
    return out


def _words(relation: str | None) -> str:
    return {"on": "stands on", "beside": "stands beside"}.get(relation or "", "stands apart from")


def rigid_fit(demo_xy: np.ndarray, scene_xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The planar rigid move (Kabsch) that best puts points ``demo_xy`` (n, 2) onto ``scene_xy`` (n, 2).

    Returns the translation (2,) of the centroid, the turn (degrees) and the
    largest distance (m) left between a moved demo point and its scene point.
    """
    a, b = np.asarray(demo_xy, float).reshape(-1, 2), np.asarray(scene_xy, float).reshape(-1, 2)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    if len(a) < 2:
        return cb - ca, 0.0, 0.0
    h = (a - ca).T @ (b - cb)
    angle = float(np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1]))
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    residual = float(np.linalg.norm((a - ca) @ rot.T + cb - b, axis=1).max())
    return cb - ca, float(np.degrees(angle)), residual
