"""The gripper's events on the learned trajectory (step 2 of :mod:`lfd_gripper.segmenter`).

Each event's end-effector pose is compared with the GMR trajectory; the closest point (position
distance plus ``orientation_weight_m`` metres per radian of orientation difference, searched
forward from the previous event so that the points stay in order) is that recording's action
point. Beyond the paper, the gripper's pose relative to the objects at each event is recorded
too (:func:`offsets`), so that the executors can pin the action points to the perceived objects.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.geometry import compose, flat_pose, relation, relative
from lfd.types import ArmStream, ObjectObservation, Recording
from lfd_gripper.events import Grasp

__all__ = ["map_events", "offsets"]


def map_events(
    stream: ArmStream, grasps: list[Grasp], traj_pose: np.ndarray, orientation_weight_m: float
) -> list[tuple[int, int]]:
    """Closest learned-trajectory index (into ``traj_pose`` (m, 7)) of every grasp and release of one recording."""
    out, start = [], 0
    for g in grasps:
        pair = []
        for sample in (g.on, g.off):
            i = _closest(stream.pose[sample], traj_pose, start, orientation_weight_m)
            pair.append(i)
            start = min(i + 1, len(traj_pose) - 1)
        out.append((pair[0], pair[1]))
    return out


def _closest(pose: np.ndarray, traj_pose: np.ndarray, start: int, orientation_weight_m: float) -> int:
    cand = traj_pose[start:]
    cost = np.linalg.norm(cand[:, :3] - pose[:3], axis=1)
    cost += orientation_weight_m * np.radians(quat.angle_deg(cand[:, 3:], pose[3:]))
    return start + int(np.argmin(cost))


def offsets(recs: list[Recording], arm: str, grasps: list[Grasp]) -> dict[str, Any]:
    """How the gripper sat on the objects at one grasp and its release, averaged over the recordings.

    Poses are in the objects' table frames (:func:`lfd.geometry.flat_pose`):
    ``grasp_offset`` (gripper at the close, from the picked object),
    ``release_offset`` (gripper at the open, from the place object),
    ``placed_offset`` (the released object, carried rigidly, from the place
    object) and the reference recording's ``relation`` ("on", "next_to").
    """
    rows, rel = [], None
    for rec, g in zip(recs, grasps):
        stream, objs = rec.arms[arm], {o.name: o for o in rec.objects}
        pick, place = objs[g.pick], objs[g.place]
        base, held = flat_pose(place.pose), relative(stream.pose[g.on], flat_pose(pick.pose))
        placed = compose(stream.pose[g.off], held)
        rows.append(
            [
                relative(flat_pose(pick.pose), stream.pose[g.on]),
                relative(base, stream.pose[g.off]),
                relative(base, placed),
            ]
        )
        rel = rel or relation(ObjectObservation(pick.name, placed, pick.size), place)
    mean = []
    for poses in zip(*rows):
        poses = np.array(poses)
        q = poses[:, 3:] * np.sign(poses[:, 3:] @ poses[0, 3:])[:, None]  # one hemisphere
        mean.append([float(v) for v in (*poses[:, :3].mean(axis=0), *quat.normalize(q.mean(axis=0)))])
    return {"grasp_offset": mean[0], "release_offset": mean[1], "placed_offset": mean[2], "relation": rel}
