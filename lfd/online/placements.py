"""What a task's grasp-release pairs did in the demonstrations: which box went where, and how."""

from __future__ import annotations

import numpy as np

from lfd.geometry import compose, flat_pose, relation, relative
from lfd.online.reproduction import action_points, arm_actions
from lfd.types import ActionPoint, ObjectObservation, Placement, Task

__all__ = ["released_pose", "placements"]


def released_pose(pose: np.ndarray, grasp: int, release: int, picked: np.ndarray) -> np.ndarray:
    """Where a rigidly held object is at ``release``, given the gripper poses (m, 7) and its pose at ``grasp`` (7,)."""
    return compose(pose[release], relative(pose[grasp], picked))


def placements(task: Task, height_tolerance_m: float = 0.015, gap_m: float = 0.05) -> list[Placement]:
    """The demonstrated placements of ``task``, in action order.

    Relation and offset come from the recordings when the segmenter recorded
    them (``task.action_points``: ``relation``, ``placed_offset``);
    otherwise they are predicted from the learned trajectory and objects.
    """
    demo = {o.name: o for o in task.objects}
    out = []
    for arm in dict.fromkeys(a.arm for a in task.actions):
        pose = task.arms[arm].trajectory.pose
        grasps, releases = arm_actions(task, arm, "grasp"), arm_actions(task, arm, "release")
        records: list[ActionPoint | None] = list(action_points(task, arm)) or [None] * len(grasps)
        for grasp, release, rec in zip(grasps, releases, records):
            pick, place = demo[grasp.object_id], demo[release.object_id]
            if rec is not None and rec.relation and rec.placed_offset is not None:
                rel, offset = rec.relation, np.asarray(rec.placed_offset, float)
            else:
                end = released_pose(pose, grasp.start, release.start, pick.pose)
                rel = relation(ObjectObservation(pick.name, end, pick.size), place, height_tolerance_m, gap_m)
                offset = relative(flat_pose(place.pose), end)
            out.append(Placement(arm, pick.name, place.name, grasp.start, release.start, rel, offset))
    return out
