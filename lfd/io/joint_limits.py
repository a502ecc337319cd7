"""The joint limits of an arm model, and the check every robot export runs on what it writes.

:func:`check_limits` refuses points whose positions leave the model's range, or whose
finite-difference velocities and accelerations exceed its limits, with :class:`JointLimitError`
(a user error, exit status 2) naming the joint, the time, the value and the limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lfd.errors import ParameterError

__all__ = ["JointLimits", "JointLimitError", "check_limits", "accelerations"]


@dataclass(frozen=True)
class JointLimits:
    """One arm model's joint limits (n joints), and where the numbers come from.

    Attributes
    ----------
    robot : str
        The model's name as a person says it (``UR10``).
    lower, upper : ndarray (n,)
        Position range, rad.
    velocity, acceleration : ndarray (n,)
        Largest speed (rad/s) and acceleration (rad/s^2) of each joint.
    source : str
        Where the numbers come from (URDF, datasheet), shown in the refusals.
    """

    robot: str
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    source: str = ""

    @classmethod
    def of(cls, info: dict[str, Any]) -> JointLimits:
        """From an executor's ``joint_limits(arm)`` dict (the same keys)."""
        return cls(
            robot=str(info["robot"]),
            lower=np.asarray(info["lower"], float),
            upper=np.asarray(info["upper"], float),
            velocity=np.asarray(info["velocity"], float),
            acceleration=np.asarray(info["acceleration"], float),
            source=str(info.get("source", "")),
        )


class JointLimitError(ParameterError):
    """An exported program would leave the robot model's joint limits."""


def accelerations(h: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Finite-difference accelerations (m-1, n) at the points between segments of durations h (m,), speeds w (m, n)."""
    return (w[1:] - w[:-1]) / ((h[1:] + h[:-1]) / 2.0)[:, None]


def _deg(x: float) -> str:
    return f"{np.degrees(x):.0f} deg"


def check_limits(
    what: str, arm: str, names: list[str], t: np.ndarray, q: np.ndarray, limits: JointLimits, fix: str = ""
) -> dict[str, float]:
    """Refuse the points ``q`` (k, n) at ``t`` (k,) of ``arm`` that leave ``limits``; return the peaks.

    Positions are checked at every point, velocities between every two (finite differences),
    accelerations at every interior point (finite differences of those). Raises
    :class:`JointLimitError` naming the first joint and time that leave a limit.

    Returns
    -------
    dict
        ``velocity_ratio`` and ``acceleration_ratio``: the largest share of a limit used (1 = at it).
    """
    t, q = np.asarray(t, float), np.asarray(q, float)
    tail = f" {fix}" if fix else ""
    src = f" ({limits.source})" if limits.source else ""

    def refuse(kind: str, k: Any, j: Any, value: float, limit: str, unit: str) -> JointLimitError:
        k, j = int(k), int(j)
        return JointLimitError(
            f"{what} would move {names[j]} ({arm} arm) {kind} {value:.3f} {unit} at t = {t[k]:.3f} s, beyond the "
            f"{limits.robot}'s {limit}{src}: expected every joint within the robot model's limits, received that "
            f"point. Nothing was written.{tail}"
        )

    low, high = q < limits.lower - 1e-9, q > limits.upper + 1e-9
    if low.any() or high.any():
        k, j = np.argwhere(low | high)[0]
        bound = limits.lower[j] if low[k, j] else limits.upper[j]
        side = "lower" if low[k, j] else "upper"
        raise refuse("to", k, j, q[k, j], f"{side} position limit of {bound:.3f} rad ({_deg(bound)})", "rad")
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ValueError(f"{what}: the times must increase strictly, received {t[k]} then {t[k + 1]}")  # lfd's bug
    peaks = {"velocity_ratio": 0.0, "acceleration_ratio": 0.0}
    if len(t) < 2:
        return peaks
    h = np.diff(t)
    w = np.diff(q, axis=0) / h[:, None]
    ratio = np.abs(w) / limits.velocity
    peaks["velocity_ratio"] = float(ratio.max())
    if ratio.max() > 1.0 + 1e-9:
        k, j = np.unravel_index(np.argmax(ratio > 1.0 + 1e-9), ratio.shape)
        vmax = limits.velocity[j]
        raise refuse("at", k, j, abs(w[k, j]), f"velocity limit of {vmax:.3f} rad/s ({_deg(vmax)}/s)", "rad/s")
    if len(t) < 3:
        return peaks
    acc = accelerations(h, w)
    ratio = np.abs(acc) / limits.acceleration
    peaks["acceleration_ratio"] = float(ratio.max())
    if ratio.max() > 1.0 + 1e-9:
        k, j = np.unravel_index(np.argmax(ratio > 1.0 + 1e-9), ratio.shape)
        amax = limits.acceleration[j]
        raise refuse("with", k + 1, j, abs(acc[k, j]), f"acceleration limit of {amax:.3f} rad/s^2", "rad/s^2")
    return peaks
