"""A reproduction that begins where the robot is: the learned start bent onto the robot's current pose."""

from __future__ import annotations

import numpy as np

from lfd import quaternion as quat
from lfd.geometry import smoothstep

__all__ = ["start_from"]


def start_from(pose: np.ndarray, start: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """The poses (m, 7) bent to begin at ``start`` (7,), the robot's current pose.

    The offset from the learned start (``pose[0]``) holds up to sample ``lo``
    (the arm waits there) and fades out (smoothstep) by sample ``hi``, the first
    action point, which stays where the objects put it. Orientation is blended
    the same way, from the start's rotation offset to none.
    """
    pose, start = np.asarray(pose, float), np.asarray(start, float)
    index = np.arange(len(pose), dtype=float)
    w = np.ones(len(pose)) if hi <= lo else 1.0 - smoothstep((index - lo) / (hi - lo))
    out = pose.copy()
    out[:, :3] += w[:, None] * (start[:3] - pose[0, :3])
    dq = quat.multiply(quat.normalize(start[3:]), quat.conjugate(pose[0, 3:]))
    dq = dq if dq[3] >= 0 else -dq
    blend = quat.normalize((1.0 - w)[:, None] * np.array([0.0, 0.0, 0.0, 1.0]) + w[:, None] * dq)
    out[:, 3:] = quat.normalize(quat.multiply(blend, pose[:, 3:]))
    return out
