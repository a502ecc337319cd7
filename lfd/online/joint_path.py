"""Joint paths for planned parts of a reproduction: the tilt of what is held, and timing within the limits.

Plain numpy; :mod:`lfd_pybullet.planner` uses them on OMPL's paths.

- :func:`tilt_deg`: how far a box held rigidly by the tool is tipped from how it was held at
  the grasp (the angle its up axis turns through), per tool orientation.
- :func:`time_path`: a joint path (waypoints) played over a given duration, each segment a
  quintic (minimum-jerk) move from rest to rest; and the share of that duration it needs within
  the velocity and acceleration limits (:func:`limit_ratio`).
"""

from __future__ import annotations

import itertools

import numpy as np

from lfd import quaternion as quat

__all__ = ["tilt_deg", "segment_times", "time_path", "limit_ratio"]


def tilt_deg(tool: np.ndarray, grasp: np.ndarray) -> np.ndarray:
    """Tilt (k,) in degrees of a box held by tools at orientations ``tool`` (k, 4) against its hold at ``grasp`` (4,).

    The box is rigid to the tool: its world up axis at the grasp is z, so at a tool orientation ``q``
    it is ``q * conj(grasp) * z``; the tilt is that vector's angle to z.
    """
    turn = quat.multiply(np.atleast_2d(tool), quat.conjugate(np.asarray(grasp, float))[None])
    up = quat.rotate(turn, np.array([0.0, 0.0, 1.0]))
    return np.degrees(np.arccos(np.clip(up[..., 2], -1.0, 1.0)))


_PEAK_V = 15.0 / 8.0  # a quintic's peak velocity over its mean velocity
_PEAK_A = 10.0 / np.sqrt(3.0)  # a quintic's peak acceleration, in units of distance / duration^2


def segment_times(
    waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, knots: np.ndarray | None = None
) -> np.ndarray:
    """The shortest duration of each piece of ``waypoints`` (k, n) between two ``knots`` (indices; default every
    waypoint), played rest to rest by a quintic along it: the joint that needs longest at its velocity (n,) and
    acceleration (n,) limits sets it (exact for a straight piece)."""
    w = np.asarray(waypoints, float)
    knots = np.arange(len(w)) if knots is None else np.asarray(knots, int)
    d = np.array([np.abs(np.diff(w[a : b + 1], axis=0)).sum(axis=0) for a, b in itertools.pairwise(knots)])
    if not len(d):
        return np.zeros(0)
    need = np.maximum(_PEAK_V * d / velocity, np.sqrt(_PEAK_A * d / acceleration))
    return np.max(need, axis=1)


def time_path(
    waypoints: np.ndarray,
    times: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    knots: np.ndarray | None = None,
) -> np.ndarray:
    """The joint path ``waypoints`` (k, n) at ``times`` (m,): ``times[0]`` at the first, ``times[-1]`` at the last.

    Each piece between two ``knots`` (indices of waypoints; default every waypoint) is a quintic
    (minimum-jerk) move along its length from rest to rest, so the corners between pieces need no
    infinite acceleration; the available time is shared in proportion to each piece's shortest
    duration (:func:`segment_times`). Returns (m, n).
    """
    w = np.asarray(waypoints, float)
    times = np.asarray(times, float)
    knots = np.arange(len(w)) if knots is None else np.asarray(knots, int)
    need = segment_times(w, velocity, acceleration, knots)
    if len(w) < 2 or need.sum() <= 0:
        return np.repeat(w[:1], len(times), axis=0)
    ends = times[0] + np.r_[0.0, np.cumsum(need)] * (times[-1] - times[0]) / need.sum()
    k = np.clip(np.searchsorted(ends, times, side="right") - 1, 0, len(need) - 1)
    u = np.clip((times - ends[k]) / np.maximum(ends[k + 1] - ends[k], 1e-12), 0.0, 1.0)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    length = np.r_[0.0, np.cumsum(np.max(np.abs(np.diff(w, axis=0)), axis=1))]  # along the path, per waypoint
    at = length[knots[k]] + s * (length[knots[k + 1]] - length[knots[k]])
    return np.stack([np.interp(at, length, w[:, j]) for j in range(w.shape[1])], axis=1)


def limit_ratio(
    waypoints: np.ndarray,
    duration: float,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    knots: np.ndarray | None = None,
    rate_hz: float = 125.0,
) -> float:
    """How many times ``duration`` s the path needs within the velocity and acceleration limits (n,).

    :func:`time_path` over ``duration``, by finite differences at ``rate_hz``: at most 1 keeps the
    limits; a larger ratio ``r`` is what the path needs (``duration * r`` is enough, since a slower
    quintic uses less of both, the acceleration with the square).
    """
    steps = max(int(np.ceil(duration * rate_hz)), 3)
    t = np.linspace(0.0, duration, steps + 1)
    q = time_path(waypoints, t, velocity, acceleration, knots)
    h = t[1] - t[0]
    v = np.diff(q, axis=0) / h
    a = np.diff(v, axis=0) / h
    return float(max(np.max(np.abs(v) / velocity), np.sqrt(np.max(np.abs(a) / acceleration))))
