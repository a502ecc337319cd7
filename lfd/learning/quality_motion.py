"""Detectors of the mistakes people make in the motion itself, each demonstration judged against the
others after :func:`lfd.learning.quality_align.align`: a ``detour`` or an ``overshoot`` (a local
excursion from the consensus path), a ``pause`` (standing still where the others move) and a
``wobble`` (high-frequency energy above the others').

Each detector returns candidate flags ``(kind, lo, hi, size)`` as own sample indices (inclusive)
and a size (m, or s for a pause); :mod:`lfd.learning.quality_flags` turns them into flags.
"""

from __future__ import annotations

import numpy as np

from lfd.learning.quality_align import Aligned, to_own, to_ref
from lfd.maths.filters import gaussian_smooth, moving_mean, moving_median, savgol_smooth

__all__ = [
    "DETOUR_M",
    "DETOUR_Z",
    "PAUSE_S",
    "WOBBLE_M",
    "WOBBLE_Z",
    "Candidate",
    "amplitudes",
    "detours",
    "excursions",
    "overshoots",
    "past_ends",
    "pauses",
    "runs",
    "wobbles",
]

Candidate = tuple[str, int, int, float]

#: an excursion from the consensus path is a detour (or an overshoot) beyond this (m) and DETOUR_Z times the
#: others' own excursions at that place (their upper quartile): teachers' paths differ by a centimetre or two
#: (the real sets: at most 2.9 cm), a detour stands out
DETOUR_M = 0.03
DETOUR_Z = 4.0
#: ... and DETOUR_PEAKS times the median of the others' largest excursions: where every teacher strays a few
#: centimetres somewhere (the simulated ones' habits), a few more is no detour
DETOUR_PEAKS = 2.5
#: the slowly varying part of a deviation (a teacher's habit: a carry 2 cm higher throughout) is its running
#: median over this share of the motion, and is not a detour
HABIT_SHARE = 0.3
#: standing still this much longer (s) than the others stand at that place is a pause
PAUSE_S = 0.6
#: ... between two stretches of motion of at least this length each (m)
PAUSE_MOVE_M = 0.02
#: the high-frequency residual (after a local cubic fit over WOBBLE_FIT_S, which follows a deliberate move
#: however fast, and leaves shaking of a few hertz) is a wobble beyond this amplitude (m) and WOBBLE_Z times
#: the others' at that place
WOBBLE_M = 0.005
WOBBLE_Z = 3.0
WOBBLE_FIT_S = 0.4
#: an overshoot is an excursion along the way the consensus came since the action began (cosine beyond this)
#: in the last OVERSHOOT_TAIL of an action (the motion between two gripper switches, or to the end)
OVERSHOOT_COS = 0.6
OVERSHOOT_TAIL = 0.5
#: a demonstration's own path that, having come within OVERSHOOT_NEAR of where an action of its own ends, goes
#: away from it again by more than OVERSHOOT_M, and OVERSHOOT_Z times the others' median, and back, overshot
OVERSHOOT_NEAR = 0.01
OVERSHOOT_M = 0.025
OVERSHOOT_Z = 3.0


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """The stretches ``[lo, hi]`` (inclusive) where ``mask`` (n,) is True."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))


def _dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if len(t) > 1 else 1.0


def _excursions(al: Aligned) -> list[np.ndarray]:
    """Per demonstration (n_i, 3): its deviation from the consensus minus its own slowly varying habit."""
    out = []
    for dev in al.deviation:
        size = max(3, int(HABIT_SHARE * len(dev)) | 1)
        out.append(dev - moving_median(dev, size))
    return out


def _others(values: list[np.ndarray], al: Aligned, i: int, q: float = 50.0) -> np.ndarray:
    """The ``q`` percentile over the other demonstrations of ``values`` (n_m,) on the reference clock, seen from
    i's samples (n_i,)."""
    m = len(al.consensus)
    on_ref = np.stack([to_ref(v, path, m) for j, (v, path) in enumerate(zip(values, al.paths)) if j != i])
    return to_own(np.percentile(on_ref, q, axis=0), al.paths[i], len(values[i]))


def _windows(score: np.ndarray, limit: np.ndarray, min_n: int) -> list[tuple[int, int, int]]:
    """Stretches where ``score`` exceeds ``limit`` for at least ``min_n`` samples, widened to where it exceeds half
    of it, merged where they meet: ``(lo, hi, peak)``."""
    found: list[tuple[int, int, int]] = []
    half = score > 0.5 * limit
    for lo, hi in runs(score > limit):
        if hi - lo + 1 < min_n:
            continue
        while lo > 0 and half[lo - 1]:
            lo -= 1
        while hi < len(score) - 1 and half[hi + 1]:
            hi += 1
        if found and lo <= found[-1][1] + 1:
            lo = found.pop()[0]
        peak = lo + int(np.argmax(score[lo : hi + 1]))
        found.append((lo, hi, peak))
    return found


def excursions(al: Aligned) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per demonstration: its excursion from the consensus (n_i, 3), its habit removed, and that excursion's size
    (n_i,), smoothed over 0.1 s (m); computed once per arm for :func:`detours`."""
    exc = _excursions(al)
    return exc, [np.linalg.norm(gaussian_smooth(e, 0.1 / _dt(t)), axis=1) for e, t in zip(exc, al.t)]


def detours(
    al: Aligned, i: int, actions: list[tuple[int, int]], exc: tuple[list[np.ndarray], list[np.ndarray]]
) -> list[Candidate]:
    """Demonstration i's local excursions from the consensus (``exc`` from :func:`excursions`): ``overshoot`` where
    one goes on along the consensus's incoming direction in the last part of an action (``actions``: reference
    index ranges), else ``detour``."""
    offsets, size = exc
    peaks = np.delete(np.array([float(s.max()) for s in size]), i)
    limit = np.maximum(max(DETOUR_M, DETOUR_PEAKS * float(np.median(peaks))), DETOUR_Z * _others(size, al, i, 75.0))
    dt = _dt(al.t[i])
    at_ref = to_own(np.arange(len(al.consensus), dtype=float), al.paths[i], len(size[i]))
    out: list[Candidate] = []
    for lo, hi, peak in _windows(size[i], limit, max(1, int(0.15 / dt))):
        k = int(round(at_ref[peak]))
        kind = "overshoot" if _is_overshoot(al, offsets[i][peak], k, actions, dt) else "detour"
        out.append((kind, lo, hi, float(size[i][peak])))
    return out


def _cos(a: np.ndarray, b: np.ndarray) -> float:
    denom = float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(a @ b) / denom if denom > 0 else 0.0


def _is_overshoot(al: Aligned, offset: np.ndarray, k: int, actions: list[tuple[int, int]], dt: float) -> bool:
    for a_lo, a_hi in actions:
        if not a_lo <= k <= a_hi or k < a_hi - OVERSHOOT_TAIL * (a_hi - a_lo):
            continue
        # along the way the action has come (a carry: from the box to here), and not across the way it goes here
        came = al.consensus[k] - al.consensus[a_lo]
        here = al.consensus[min(k + 1, len(al.consensus) - 1)] - al.consensus[max(k - int(round(1.0 / dt)), 0)]
        return _cos(came, offset) > OVERSHOOT_COS and _cos(here, offset) > 0.2
    return False


def _speeds(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    v = np.concatenate([v[:1], v]) if len(v) else np.zeros(len(p))
    return moving_mean(v, max(1, int(round(0.1 / _dt(t)))))


def pauses(al: Aligned, i: int) -> list[Candidate]:
    """Demonstration i's stretches standing still (below a tenth of its median speed, at least 5 mm/s) that last
    PAUSE_S longer than the others (their median) take over the reference samples matched to them."""
    t, p = al.t[i], al.p[i]
    v = _speeds(t, p)
    still = v < max(0.005, 0.1 * float(np.median(v)))
    dt = _dt(t)
    out: list[Candidate] = []
    c = al.consensus
    c_speed = _speeds(al.t[al.reference], c)
    w = max(1, int(round(0.25 / _dt(al.t[al.reference]))))
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    for lo, hi in runs(still):
        length = hi - lo + 1
        # a pause is a stop between two stretches of motion: arriving early and waiting at the end is not one
        if length * dt < PAUSE_S or min(travelled[lo], travelled[-1] - travelled[hi]) < PAUSE_MOVE_M:
            continue
        mine = al.paths[i]
        ks = mine[(mine[:, 1] >= lo) & (mine[:, 1] <= hi), 0]
        k_lo, k_hi = int(ks.min()), int(ks.max())
        # the others stand still here too (at the start, at the end, at a grasp): not a pause of this one
        if float(np.median(c_speed[max(0, k_lo - w) : k_hi + w + 1])) < max(0.005, 0.1 * float(np.median(c_speed))):
            continue
        others = []
        for j, path in enumerate(al.paths):
            if j != i:
                own = np.unique(path[(path[:, 0] >= k_lo) & (path[:, 0] <= k_hi), 1])
                others.append(len(own) * _dt(al.t[j]))
        excess = length * dt - float(np.median(others))
        if excess >= PAUSE_S:
            out.append(("pause", lo, hi, excess))
    return out


def amplitudes(al: Aligned) -> list[np.ndarray]:
    """Per demonstration (n_i,): the amplitude of its high-frequency residual (sqrt 2 times its RMS over 0.5 s
    after a cubic Savitzky-Golay fit over WOBBLE_FIT_S: a sine of amplitude a gives about a), m; once per arm for
    :func:`wobbles`."""
    amp = []
    for t, p in zip(al.t, al.p):
        dt = _dt(t)
        width = max(5, int(WOBBLE_FIT_S / dt) | 1)
        resid = p - savgol_smooth(p, width, 3) if len(p) > width else np.zeros_like(p)
        power = moving_mean((resid**2).sum(axis=1), max(1, int(round(0.5 / dt))))
        amp.append(np.sqrt(2.0 * np.maximum(power, 0.0)))
    return amp


def wobbles(al: Aligned, i: int, amp: list[np.ndarray]) -> list[Candidate]:
    """Demonstration i's stretches whose high-frequency amplitude (``amp`` from :func:`amplitudes`) is above
    WOBBLE_M and WOBBLE_Z times the others' at that place and overall."""
    typical = float(np.median(np.concatenate([a for j, a in enumerate(amp) if j != i])))
    limit = np.maximum(WOBBLE_M, WOBBLE_Z * np.maximum(_others(amp, al, i), typical))
    dt = _dt(al.t[i])
    return [("wobble", lo, hi, float(amp[i][peak])) for lo, hi, peak in _windows(amp[i], limit, int(0.3 / dt))]


def overshoots(
    al: Aligned, i: int, past: list[list[tuple[int, int, float, int]]], exc: tuple[list[np.ndarray], list[np.ndarray]]
) -> list[Candidate]:
    """Demonstration i going on past where an action of its own ends (``past`` from :func:`past_ends`) beyond
    OVERSHOOT_M and OVERSHOOT_Z times the others' median, and off the consensus by at least half of it where it
    is farthest (``exc`` from :func:`excursions`: a letter whose stroke passes its end point is no overshoot).
    Its own path, so that no alignment hides a few centimetres."""
    level = float(np.median([f[2] for j, found in enumerate(past) if j != i for f in found] or [0.0]))
    limit = max(OVERSHOOT_M, OVERSHOOT_Z * level)
    off = exc[1][i]
    return [("overshoot", lo, hi, size) for lo, hi, size, peak in past[i] if size > limit and off[peak] >= 0.5 * size]


def past_ends(al: Aligned, grippers: list[np.ndarray]) -> list[list[tuple[int, int, float, int]]]:
    """Per demonstration, per action end (a gripper switch, its last sample): ``(lo, hi, size)``, the stretch from
    its first arrival at the end point to its return, and how far (m) it went away in between; once per arm for
    :func:`overshoots`."""
    return [_past_ends(p, np.asarray(g, bool)) for p, g in zip(al.p, grippers)]


def _past_ends(p: np.ndarray, gripper: np.ndarray) -> list[tuple[int, int, float, int]]:
    """``(lo, hi, size, peak)`` per action end of ``p`` (n, 3): from the first time it comes within OVERSHOOT_NEAR of
    the end point to when it is back, how far (m) it went from it in between, and where it was farthest."""
    ends = [*np.flatnonzero(np.diff(gripper.astype(np.int8))).tolist(), len(p) - 1]
    starts = [0, *(e + 1 for e in ends[:-1])]
    out = []
    for s, e in zip(starts, ends, strict=True):
        away = np.linalg.norm(p[s : e + 1] - p[e], axis=1)
        near = np.flatnonzero(away <= OVERSHOOT_NEAR)
        if not len(near) or near[0] == 0:
            continue
        arrive = int(near[0])
        peak = arrive + int(np.argmax(away[arrive:]))
        back = np.flatnonzero(away[peak:] <= 0.2 * away[peak])
        hi = peak + (int(back[0]) if len(back) else len(away) - 1 - peak)
        out.append((s + arrive, s + hi, float(away[peak]), s + peak))
    return out
