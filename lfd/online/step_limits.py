"""The preview's step check: no step between two samples beyond what the demonstrations did.

A robot told to move several centimetres, or to turn tens of degrees, between two samples faults
or whips. The bound comes from the demonstrations the task was learned from: at learning time,
:func:`demonstrated_limits` takes each arm's selected recordings' own largest speeds (their
largest step between two of their samples over that interval: metres and degrees per second) and
stores them, with :data:`MARGIN`, in the task's ``provenance["step_limits"]``. In the preview,
:func:`within_step_limits` allows each step of the reproduction at most that speed times the
step's own time interval times the margin, so the bound is the same whatever the sampling rates
(the speeds are taken at least :data:`FLOOR_M_S` and :data:`FLOOR_DEG_S`).
A task learned before lfd stored the limits passes, and its details say that no bound is known.

The check is named ``within_step_limits`` in ``ExecutionReport.checks`` (both built-in
executors), its measurements ``details["step_limits"][arm]`` (``ok``, ``t_s``, ``step_m``,
``turn_deg``, ``bound_m``, ``bound_deg``, ``why``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.types import ArmStream, Reproduction, Task

__all__ = ["CHECK", "FLOOR_DEG_S", "FLOOR_M_S", "MARGIN", "demonstrated_limits", "step_words", "within_step_limits"]

CHECK = "within_step_limits"
#: the reproduction may move this many times as fast as the demonstrations' fastest (it is adapted to
#: objects that moved, which shortens or lengthens its stretches)
MARGIN = 2.0
#: the speeds allowed at least (before the margin): demonstrations that never turn (a tool held pointing
#: down, position-only recordings) would otherwise allow no turn at all, not even towards a turned box
FLOOR_M_S = 0.05
FLOOR_DEG_S = 30.0


def demonstrated_limits(streams: Sequence[ArmStream], margin: float = MARGIN) -> dict[str, float]:
    """The largest speeds of one arm's demonstrations, from their own samples (JSON data).

    Parameters
    ----------
    streams : sequence of ArmStream
        The arm's selected recordings (``t`` (n,), ``pose`` (n, 7)).
    margin : float

    Returns
    -------
    dict
        ``speed_m_s`` and ``angular_speed_deg_s`` (the largest step between two consecutive samples of
        any of them over that step's interval), ``margin``, ``n_demonstrations``.
    """
    speed, turn = 0.0, 0.0
    for s in streams:
        if len(s.t) < 2:
            continue
        dt = np.diff(s.t)
        speed = max(speed, float(np.max(np.linalg.norm(np.diff(s.pose[:, :3], axis=0), axis=1) / dt)))
        turn = max(turn, float(np.max(quat.angle_deg(s.pose[1:, 3:], s.pose[:-1, 3:]) / dt)))
    return {"speed_m_s": speed, "angular_speed_deg_s": turn, "margin": float(margin), "n_demonstrations": len(streams)}


def _arm_check(arm: str, t: np.ndarray, pose: np.ndarray, limits: Mapping[str, float]) -> dict[str, Any]:
    """The worst step of one arm's played samples, ``t`` (m,) and ``pose`` (m, 7), against its limits."""
    if len(t) < 2:
        return {"ok": True, "why": f"{arm} arm: fewer than two samples played"}
    dt = np.diff(t)
    step = np.linalg.norm(np.diff(pose[:, :3], axis=0), axis=1)  # (m - 1,)
    turn = quat.angle_deg(pose[1:, 3:], pose[:-1, 3:])
    margin = float(limits["margin"])
    speed = max(float(limits["speed_m_s"]), FLOOR_M_S)
    turning = max(float(limits["angular_speed_deg_s"]), FLOOR_DEG_S)
    bound_m = margin * speed * dt
    bound_deg = margin * turning * dt
    # the step that goes furthest beyond its bound (a zero bound: any motion at all is beyond it)
    ratio = np.maximum(step / np.maximum(bound_m, 1e-12), turn / np.maximum(bound_deg, 1e-12))
    i = int(np.argmax(ratio))
    ok = bool(np.all(step <= bound_m + 1e-9) and np.all(turn <= bound_deg + 1e-9))
    out: dict[str, Any] = {
        "ok": ok,
        "t_s": [round(float(t[i]), 3), round(float(t[i + 1]), 3)],
        "step_m": float(step[i]),
        "turn_deg": float(turn[i]),
        "bound_m": float(bound_m[i]),
        "bound_deg": float(bound_deg[i]),
        "max_step_m": float(step.max()),
        "max_turn_deg": float(turn.max()),
    }
    sizes = (
        f"{1000 * out['step_m']:.1f} mm and {out['turn_deg']:.1f} degrees between the samples at "
        f"{out['t_s'][0]:.2f} s and {out['t_s'][1]:.2f} s"
    )
    bound = (
        f"{1000 * out['bound_m']:.1f} mm and {out['bound_deg']:.1f} degrees (the demonstrations' fastest, "
        f"{float(limits['speed_m_s']):.3f} m/s and {float(limits['angular_speed_deg_s']):.0f} deg/s, taken at least "
        f"{FLOOR_M_S:g} m/s and {FLOOR_DEG_S:g} deg/s, times {margin:g})"
    )
    if ok:
        out["why"] = f"{arm} arm: its largest step against its bound: {sizes}, within {bound}"
    else:
        out["why"] = (
            f"{arm} arm moves {sizes}: beyond the bound for that interval, {bound}. A robot faults or whips on "
            "such a step: show the demonstrations again more steadily there, or relearn with selector.k=2"
        )
    return out


def within_step_limits(task: Task, rep: Reproduction) -> tuple[bool, dict[str, Any]]:
    """Whether every step of the reproduction's played samples stays within the task's step limits.

    Each arm's samples in ``rep.window[arm]`` (its active part) are checked against
    ``task.provenance["step_limits"][arm]`` (:func:`demonstrated_limits`).

    Returns
    -------
    ok : bool
    details : dict of arm to dict
        ``ok``, ``t_s`` (the worst step's two times), ``step_m``, ``turn_deg``, ``bound_m``,
        ``bound_deg``, ``max_step_m``, ``max_turn_deg`` and ``why`` (a sentence naming the arm, the
        times and the sizes); an arm without stored limits has only ``ok`` (true) and ``why``.
    """
    stored = task.provenance.get("step_limits") or {}
    details: dict[str, Any] = {}
    for arm in rep.arm_order:
        limits = stored.get(arm)
        if not limits:
            details[arm] = {
                "ok": True,
                "why": f"{arm} arm: no step limits stored (task {task.name!r} was learned before lfd stored them)",
            }
            continue
        start, stop = rep.window.get(arm, (0, len(rep.t[arm])))
        details[arm] = _arm_check(arm, rep.t[arm][start:stop], rep.pose[arm][start:stop], limits)
    return all(d["ok"] for d in details.values()), details


def step_words(details: Mapping[str, Any]) -> str:
    """The check's value in words: each failing arm's sentence, else each arm's largest step against its bound."""
    arms = details.get("step_limits") or {}
    failed = [str(d.get("why", "")) for d in arms.values() if isinstance(d, dict) and not d.get("ok", True)]
    return "; ".join(failed or [str(d.get("why", "")) for d in arms.values() if isinstance(d, dict)])
