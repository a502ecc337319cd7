"""Known faults that the simulated teacher can put into a stored task, to test what repairs them.

:func:`low_carry` is the one of the corrective-demonstration benchmark: the carry of
one arm sags by ``depth_m`` over most of its length, so that the carried box runs
into the place box (C) before it is set down, while the action points, the other
actions and the other arm stay exactly as they were.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from lfd.geometry import smoothstep
from lfd.learning.correction import window
from lfd.types import ArmModel, LearnedTrajectory, Task

__all__ = ["low_carry"]


def low_carry(task: Task, arm: str = "left", depth_m: float = 0.1, action: str | int = "carry") -> Task:
    """``task`` with its ``arm``'s carry lowered by ``depth_m`` (a smooth sag, none at the action points).

    The sag rises over the first fifth of the carry and ends in its last tenth: the box is carried
    low until it is nearly over the place box, and pushed into it from the side.

    Returns
    -------
    Task
        Version 0, its provenance naming the fault (``provenance["fault"]``).
    """
    part = window(task, arm, action)
    traj = task.arms[arm].trajectory
    u = np.linspace(0.0, 1.0, part.hi - part.lo + 1)
    sag = np.minimum(smoothstep(u / 0.2), smoothstep((1.0 - u) / 0.12))
    pose = traj.pose.copy()
    pose[part.lo : part.hi + 1, 2] -= depth_m * sag
    arms = dict(task.arms)
    arms[arm] = ArmModel(task.arms[arm].model, LearnedTrajectory(traj.t, pose, traj.covariance))
    fault = {"kind": "low_carry", "arm": arm, "action": part.index, "depth_m": float(depth_m)}
    return dataclasses.replace(task, arms=arms, provenance={**task.provenance, "fault": fault}, version=0)
