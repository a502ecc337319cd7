"""Known faults and obstacles that the simulated cell can put in a task's way, to test what repairs them.

- :func:`low_carry` (the corrective-demonstration benchmark): the carry of one arm
  sags by ``depth_m`` over most of its length, so that the carried box runs into
  the place box (C) before it is set down, while the action points, the other
  actions and the other arm stay exactly as they were.
- :func:`obstacle_on_path` (the obstacle-avoidance benchmark): a post standing on
  the table under the learned carry of one arm, where the carried box would hit it,
  as far from the grasp and the release as the carry allows.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from lfd.geometry import smoothstep
from lfd.learning.correction import window
from lfd.online.detour import carried_sizes
from lfd.online.matching import assign
from lfd.online.obstacles import overlap
from lfd.online.reproduction import reproduce
from lfd.types import ArmModel, LearnedTrajectory, ObjectObservation, Task

__all__ = ["low_carry", "obstacle_on_path"]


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


def obstacle_on_path(
    task: Task,
    scene: tuple[ObjectObservation, ...],
    arm: str = "left",
    table_height: float = 0.75,
    width_m: float = 0.05,
    overlap_m: float = 0.03,
    share: float = 0.5,
    name: str = "post",
) -> ObjectObservation:
    """A post on the table that ``arm``'s reproduction on ``scene`` carries its box into.

    Its top is ``overlap_m`` above the carried box's bottom at the chosen carry sample: the
    one, among the carry samples that are farthest from both the grasp and the release
    point, at position ``share`` (0 = earliest, 1 = latest) of them. It is ``width_m`` wide, or
    narrower where that would touch a box of the scene (1 cm at the least).
    """
    rep = reproduce(task, assign(task, scene, 0.01))
    pose, grip = rep.pose[arm], np.asarray(rep.gripper[arm], bool)
    held = np.flatnonzero(grip)
    grasp, release = pose[held[0], :2], pose[held[-1] + 1, :2]
    carry = np.arange(held[0], held[-1] + 1)
    xy = pose[carry, :2]
    away = np.minimum(np.linalg.norm(xy - grasp, axis=1), np.linalg.norm(xy - release, axis=1))
    best = carry[away >= 0.9 * away.max()]
    k = int(best[int(round(share * (len(best) - 1)))])
    bottom = pose[k, 2] - carried_sizes(task, rep, arm)[k, 2]
    height = max(bottom + overlap_m - table_height, 0.01)
    centre = np.array([pose[k, 0], pose[k, 1], table_height + height / 2, 0.0, 0.0, 0.0, 1.0])
    # as wide as asked, but never touching a box of the scene (a short carry leaves little room)
    for width in np.linspace(width_m, 0.01, 9):
        post = ObjectObservation(name, centre, np.array([width, width, height]))
        if not any(overlap(post, obj, 0.01) for obj in scene):
            return post
    return post


def tall_post(
    task: Task,
    scene: tuple[ObjectObservation, ...],
    rng: np.random.Generator,
    table_height: float = 0.75,
    name: str = "post",
) -> tuple[ObjectObservation, str, int]:
    """A tall post (30-40 cm high, 4-6 cm wide) on the table 10-20 cm from one of the task's action points.

    The action point (a grasp or a release of either arm) and the post's bearing from it are drawn
    from ``rng``; a post that would touch a box of the scene (within 1 cm) is drawn again.

    Returns
    -------
    post : ObjectObservation
    arm : str
        The arm whose action point it stands by.
    sample : int
        That action point's sample in the arm's reproduction.
    """
    rep = reproduce(task, assign(task, scene, 0.01))
    points = []
    for arm in rep.arm_order:
        grip = np.asarray(rep.gripper[arm], bool)
        points += [(arm, int(k)) for k in np.flatnonzero(grip[1:] != grip[:-1])]
    while True:
        arm, k = points[int(rng.integers(len(points)))]
        height, width = rng.uniform(0.30, 0.40), rng.uniform(0.04, 0.06)
        bearing, gap = rng.uniform(0.0, 2 * np.pi), rng.uniform(0.10, 0.20)
        xy = rep.pose[arm][k, :2] + gap * np.array([np.cos(bearing), np.sin(bearing)])
        centre = np.array([xy[0], xy[1], table_height + height / 2, 0.0, 0.0, 0.0, 1.0])
        post = ObjectObservation(name, centre, np.array([width, width, height]))
        if not any(overlap(post, obj, 0.01) for obj in scene):
            return post, arm, k
