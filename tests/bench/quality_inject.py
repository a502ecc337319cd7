"""Mistakes of the kinds people make, injected into a copy of one demonstration (for bench_quality_report and
tests/learning/test_quality_flags.py).

:func:`inject` returns the changed ``(t, pose, gripper)`` and the window (s, on the changed clock) that the
mistake occupies. Sizes: detour, wobble, overshoot in metres (peak offset; a wobble's amplitude), pause and
regrasp in seconds. ``where`` in (0, 1) places the mistake along the motion.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import minimum_filter1d

from lfd.geometry import min_jerk

Stream = tuple[np.ndarray, np.ndarray, np.ndarray]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _across(pos: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """A unit direction across the motion at sample k (in the plane for planar data)."""
    lo, hi = max(0, k - 5), min(len(pos) - 1, k + 5)
    along = _unit(pos[hi] - pos[lo])
    planar = np.ptp(pos[:, 2]) < 1e-9
    r = rng.normal(size=3)
    if planar:
        r[2] = 0.0
    side = r - (r @ along) * along
    return _unit(side)


def inject(stream: Stream, kind: str, size: float, where: float, rng: np.random.Generator) -> tuple[Stream, tuple]:
    """One mistake in a copy of ``stream`` = ``(t (n,), pose (n, 7), gripper (n,))``; returns it and its window."""
    t, pose, grip = (np.array(x, copy=True) for x in stream)
    dt = float(np.median(np.diff(t)))
    n = len(t)
    k = int(where * (n - 1))
    if kind == "detour":  # a bump across the path over a tenth of the motion
        half = max(2, int(0.05 * n))
        lo, hi = max(0, k - half), min(n - 1, k + half)
        u = np.linspace(0.0, 1.0, hi - lo + 1)
        pose[lo : hi + 1, :3] += np.outer(np.sin(np.pi * u) ** 2 * size, _across(pose[:, :3], k, rng))
        return (t, pose, grip), (float(t[lo]), float(t[hi]))
    if kind == "wobble":  # 1.5 s of 3-5 Hz shaking, tapered in and out
        w = int(1.5 / dt)
        lo, hi = max(0, k - w // 2), min(n - 1, k + w // 2)
        u = np.linspace(0.0, 1.0, hi - lo + 1)
        f = rng.uniform(3.0, 5.0)
        wave = np.sin(2 * np.pi * f * (t[lo : hi + 1] - t[lo])) * np.minimum(1.0, np.minimum(u, 1 - u) / 0.15)
        pose[lo : hi + 1, :3] += np.outer(wave * size, _across(pose[:, :3], k, rng))
        return (t, pose, grip), (float(t[lo]), float(t[hi]))
    if kind == "pause":  # stands still for `size` s where it was moving
        speed = np.linalg.norm(np.gradient(pose[:, :3], axis=0), axis=1)
        # where it moves briskly: half the median speed of its moving samples (an arm may wait for most of a
        # session while the other one works; a pause next to that wait would only lengthen it)
        brisk = 0.5 * np.median(speed[speed > 0.01 * speed.max()])
        # ... and still moving a second either side (a pause just before a wait is matched to that wait)
        around = minimum_filter1d(speed, size=max(3, int(2.0 / dt)), mode="nearest")
        moving = np.flatnonzero((speed > brisk) & (around > 0.2 * brisk))
        moving = moving if len(moving) else np.flatnonzero(speed > brisk)
        k = int(moving[np.argmin(np.abs(moving - k))])
        m = int(round(size / dt))
        pose = np.concatenate([pose[:k], np.repeat(pose[k : k + 1], m, axis=0), pose[k:]])
        grip = np.concatenate([grip[:k], np.repeat(grip[k : k + 1], m), grip[k:]])
        t = t[0] + np.arange(len(pose)) * dt
        return (t, pose, grip), (float(t[k]), float(t[k + m]))
    if kind == "overshoot":  # goes on past the end point along its last direction and comes back
        return _overshoot(t, pose, grip, size, dt)
    if kind == "regrasp":  # lets go for `size` s inside the grasp and grasps again
        held = np.flatnonzero(grip)
        k = int(held[int(where * (len(held) - 1))])
        m = max(1, int(round(size / dt)))
        lo = min(k, int(held[-1]) - m - 1)
        grip[lo : lo + m] = False
        return (t, pose, grip), (float(t[lo]), float(t[lo + m - 1]))
    raise ValueError(f"unknown mistake kind {kind!r}")


def _overshoot(t: np.ndarray, pose: np.ndarray, grip: np.ndarray, size: float, dt: float) -> tuple[Stream, tuple]:
    """From where it last moved briskly (30 % of its median speed), straight on past the end point by ``size``
    and back onto it (min-jerk moves), then still: the slow creep onto the end point replaced by an overshoot."""
    pos = pose[:, :3]
    end = pos[-1].copy()
    speed = np.linalg.norm(np.gradient(pos, axis=0), axis=1) / dt
    fast = np.flatnonzero(speed > 0.3 * np.median(speed))
    k = int(fast[-1]) if len(fast) else len(t) - 2
    gap = end - pos[k]
    direction = _unit(gap) if np.linalg.norm(gap) > 0.01 else _unit(pos[k] - pos[max(0, k - 5)])
    beyond = end + size * direction
    out_n = max(2, int(np.linalg.norm(beyond - pos[k]) / max(speed[k], 0.05) / dt * 1.5))
    back_n = int(0.8 / dt)
    u_out, u_back = min_jerk(np.linspace(0, 1, out_n)), min_jerk(np.linspace(0, 1, back_n))
    path = np.vstack([pos[k] + np.outer(u_out, beyond - pos[k]), beyond + np.outer(u_back, end - beyond)])
    n_new = max(len(t), k + len(path) + 1)
    new = np.repeat(pose[-1:], n_new, axis=0)
    new[: k + 1] = pose[: k + 1]
    new[k + 1 : k + 1 + len(path), :3] = path
    grip = np.concatenate([grip, np.repeat(grip[-1:], n_new - len(grip))])[:n_new]
    t = t[0] + np.arange(n_new) * dt
    return (t, new, grip), (float(t[k]), float(t[k + len(path)]))
