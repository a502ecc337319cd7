"""One blocked part of an arm's path replanned (:func:`replan`), for :func:`lfd_pybullet.planner.plan_arm`.

A part away from the action points gets an OMPL plan between the clear configurations around
it. A part at an action point keeps the tool's learned poses there and changes the IK branch:
the branches are tried closest first, and the change is placed at the action point itself or,
when the box held there cannot stay within ``max_tilt_deg`` during the change, before the
grasp of that box (the carry then runs in the new branch). The reasons it fails are kept, so
that the refusal names the blocker and the option that would allow it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.online.avoidance import clearance as clearance_of

__all__ = ["replan"]

_PAD = 2  # samples kept clear on either side of a blocked part before the plan starts and ends


def _blockers(s: Any) -> str:
    return ", ".join(repr(n) for n in s.world.obstacle_bodies) or "the obstacles"


def _room(s: Any, lo: int, hi: int) -> tuple[int, int]:
    """The samples around lo..hi up to the nearest action zones (or the window's ends)."""
    before = [s.zone(k)[1] for k in s.actions if s.zone(k)[1] <= lo]
    after = [s.zone(k)[0] for k in s.actions if s.zone(k)[0] >= hi]
    return max(before + [s.lo]), min(after + [s.hi - 1])


def _between(s: Any, q: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, tuple[int, int]] | str:
    first, last = _room(s, lo, hi)
    a, b = max(lo - _PAD, first), min(hi + _PAD, last)
    s.slow = 0.0
    path = s.plan_between(q[a], q[b], a, b, s.opts["max_tilt_deg"])
    if path is None and s.slow > 0 and (a, b) != (first, last):  # more of the learned time around it
        a, b = first, last
        s.slow = 0.0
        path = s.plan_between(q[a], q[b], a, b, s.opts["max_tilt_deg"])
    if path is None:
        return _why_not(s, a, b, f"between t = {s.t[a]:.2f} and {s.t[b]:.2f} s")
    q = q.copy()
    q[a : b + 1] = path
    return q, (a, b)


def _why_not(s: Any, a: int, b: int, where: str, tried: str = "") -> str:
    """Why no plan was found from sample a to b: too slow for the limits, the tilt of the held box, or none."""
    from lfd_pybullet.planner import action_name

    what = action_name(s.task, s.arm, a + 1)
    if getattr(s, "slow", 0.0) > 0:
        return (
            f"at the {what} ({where}), the plan around {_blockers(s)} needs {s.slow:.1f} s within the joint "
            f"velocity and acceleration limits, the learned part lasts {s.t[b] - s.t[a]:.1f} s; move the obstacle"
        )
    limit = s.opts["max_tilt_deg"]
    if s.held[a] is not None and limit < 180:
        return (
            f"at the {what} ({where}), {tried or 'a plan'} would have to tip the held box {s.held[a][0]!r} "
            f"beyond max_tilt_deg = {limit:g} to clear {_blockers(s)} (none found within planning_time_s = "
            f"{s.opts['planning_time_s']:g} s); allow it with executor.max_tilt_deg=180, or give more time with "
            "executor.planning_time_s"
        )
    return (
        f"at the {what} ({where}), no joint-space plan clears {_blockers(s)} by clearance_m = "
        f"{s.opts['clearance_m']:.3f} m within max_deviation_m = {s.opts['max_deviation_m']:.2f} m and "
        f"planning_time_s = {s.opts['planning_time_s']:g} s; raise executor.planning_time_s or "
        "executor.max_deviation_m, or move the obstacle"
    )


def _candidates(s: Any, touched: list[int]) -> list[list[int]]:
    """The action points whose zones change branch: those touched; then out to the grasp and the release of what is
    held at either end, so that the change happens while nothing is held."""
    first, last = s.zone(touched[0])[0], s.zone(touched[-1])[1]
    back = [k for k in s.actions if s.held[first] is not None and abs(k + 1 - s.grasp_of[first]) <= 1]
    ahead = [k for k in s.actions if s.held[last] is not None and abs(k + 1 - s.release_of[last]) <= 1]
    out = [touched, back + touched, touched + ahead, back + touched + ahead]
    return [c for i, c in enumerate(out) if c not in out[:i]]


def _span(s: Any, zs: int, ze: int, k0: int, qz: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The learned tool poses zs..ze followed in the branch of ``qz`` (the configuration at sample k0), forwards
    and backwards from it; and their clearance. None where inverse kinematics leaves the poses or the table."""
    ahead = s.check.follow(s.pose[k0 : ze + 1], qz)
    back = s.check.follow(s.pose[zs : k0 + 1][::-1], qz)[::-1]
    span = np.vstack([back[:-1], ahead])
    for k in range(0, len(span), 3):
        err, ang = s.check.pose_error(span[k], s.pose[zs + k])
        if err > 5e-3 or ang > 3.0 or s.check.below_table():
            return None
    clearance = s.opts["clearance_m"]
    d = s.check.path_distances(span, s.held[zs : ze + 1], clearance + 0.02)
    zones = np.zeros(len(span), bool)
    for k in s.actions:
        lo, hi = s.zone(k)
        zones[max(lo - zs, 0) : max(hi + 1 - zs, 0)] = True
    for lo, hi in _inner_runs(d < clearance - 1e-3):  # between two zones of the new branch: an OMPL plan there
        if zones[lo : hi + 1].any():
            return span, float(d.min())
        a, b = int(np.flatnonzero(zones[: lo + 1])[-1]), int(lo + np.flatnonzero(zones[lo:])[0])
        path = s.plan_between(span[a], span[b], zs + a, zs + b, s.opts["max_tilt_deg"])
        if path is None:
            return span, float(d.min())
        span[a : b + 1] = path
    return span, clearance if (d < clearance - 1e-3).any() else float(d.min())


def _inner_runs(blocked: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.r_[0, blocked.astype(int), 0]))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def replan(s: Any, q: np.ndarray, blocked: np.ndarray, lo: int, hi: int) -> tuple[np.ndarray, tuple[int, int]] | str:
    """``q`` (m, n) with the blocked samples lo..hi replanned, and the planned samples; or why it cannot be."""
    touched = [k for k in s.actions if blocked[s.zone(k)[0] : s.zone(k)[1] + 1].any()]
    if not touched:
        return _between(s, q, lo, hi)
    clearance = s.opts["clearance_m"]
    rng = np.random.default_rng(lo)
    best, why, times = -np.inf, "", s.t.copy()
    for cand in _candidates(s, touched):
        zs, ze = s.zone(cand[0])[0], s.zone(cand[-1])[1]
        # a branch change is a large joint motion: it takes the time up to the neighbouring action zones
        a, b = _room(s, zs, zs)[0], _room(s, ze, ze)[1]
        k0 = s.zone(touched[0])[0]  # where the blocked zone starts: its branches
        options = [qz for qz in s.check.branches(s.pose[k0], rng) if np.max(np.abs(qz - q[k0])) > 0.3]
        options.sort(key=lambda qz: float(np.sum(np.abs(qz - q[k0]))))
        for qz in options[:5]:
            if s.late():
                break
            s.t = times.copy()  # a failed try's slower parts are undone
            got = _span(s, zs, ze, k0, qz)
            if got is None:
                continue
            span, d = got
            best = max(best, d)
            if d < clearance - 1e-3:
                continue
            s.slow = 0.0
            head = s.plan_between(q[a], span[0], a, zs, s.opts["max_tilt_deg"]) if a < zs else span[:1]
            if head is None:
                why = _why_not(s, a, zs, f"t = {s.t[a]:.2f} to {s.t[zs]:.2f} s", "changing the arm's IK branch")
                continue
            tail = s.plan_between(span[-1], q[b], ze, b, s.opts["max_tilt_deg"]) if ze < b else span[-1:]
            if tail is None:
                why = _why_not(s, ze, b, f"t = {s.t[ze]:.2f} to {s.t[b]:.2f} s", "changing the arm's IK branch")
                continue
            out = q.copy()
            out[a : zs + 1], out[zs : ze + 1], out[ze : b + 1] = head, span, tail
            return out, (a, b)
    s.t = times
    if why:
        return why
    from lfd_pybullet.planner import action_name

    k = touched[0]
    zs, ze = s.zone(k)
    tool = float(clearance_of(s.pose[zs : ze + 1], carried(s, zs, ze), s.opts["obstacles"])[0].min())
    alone = f"; the tool and what it holds alone keep {tool:.3f} m there" if tool < clearance else ""
    kept = f"the best keeps {best:.3f} m" if np.isfinite(best) else "no other branch was found"
    return (
        f"at the {action_name(s.task, s.arm, k + 1)} (t = {s.t[k]:.2f} s), no IK branch of the arm clears "
        f"{_blockers(s)} by clearance_m = {clearance:.3f} m with the tool at its learned poses ({kept}{alone}); "
        "move the obstacle, or lower executor.clearance_m"
    )


def carried(s: Any, lo: int, hi: int) -> np.ndarray:
    """The size (k, 3) of what the arm holds at samples lo..hi (zeros where nothing)."""
    return np.array([s.sizes[h[0]] if h is not None else np.zeros(3) for h in s.held[lo : hi + 1]])
