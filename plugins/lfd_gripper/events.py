"""The grasps of one recording (step 1 of :mod:`lfd_gripper.segmenter`): gripper events and the objects they label.

At each gripper close the object nearest to the gripper is the *picked* one (within
``grasp_tolerance_m`` of its box); at the following open the *place* object is the nearest
other object to the release point (within ``place_tolerance_m``). A release over the picked
object's own footprint followed by a new grasp of it (a box lost and regrasped) counts as one
grasp, from the last close.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfd.errors import DataError
from lfd.geometry import point_box_distance
from lfd.types import ObjectObservation, Recording

__all__ = ["Grasp", "find_grasps"]


@dataclass(frozen=True)
class Grasp:
    """One grasp-release pair in one recording (sample indices and labelled object names)."""

    on: int
    off: int
    pick: str
    place: str


def find_grasps(rec: Recording, arm: str, grasp_tolerance_m: float, place_tolerance_m: float) -> list[Grasp]:
    """The grasp-release pairs of ``rec``'s arm ``arm`` with their picked and place objects."""
    stream = rec.arms[arm]
    where = f"Recording {rec.name!r}, arm {arm!r},"
    if not stream.has_gripper_events:
        state = "closed" if stream.gripper[0] else "open"
        raise DataError(
            f"{where} has no gripper event: expected the gripper to close (grasp) and open (release) at "
            f"least once, received a gripper that stays {state} for all {len(stream)} samples. Record the "
            "gripper status with the demonstration, or leave this recording out."
        )
    grip = stream.gripper.astype(int)
    ons = np.flatnonzero(np.diff(grip) == 1) + 1
    offs = np.flatnonzero(np.diff(grip) == -1) + 1
    if stream.gripper[0] or stream.gripper[-1] or len(ons) != len(offs):
        raise DataError(
            f"{where} has unpaired gripper events: expected the gripper open at the start and the end and "
            f"every close followed by an open, received closes at samples {ons.tolist()} and opens at "
            f"samples {offs.tolist()} (gripper {'closed' if stream.gripper[0] else 'open'} at the start, "
            f"{'closed' if stream.gripper[-1] else 'open'} at the end). Trim or fix the recording."
        )
    if not rec.objects:
        raise DataError(
            f"{where} has no perceived objects: expected the objects on the table at the start of the "
            "recording (Recording.objects), received none. Record the scene with the demonstration "
            "(a source that perceives objects), or add them to the recording."
        )
    found = []
    picks = [
        _nearest(
            rec,
            where,
            stream.pose[on, :3],
            exclude=None,
            kind="grasp",
            sample=int(on),
            tolerance=grasp_tolerance_m,
            key="grasp_tolerance_m",
        )
        for on in ons
    ]
    by_name = {o.name: o for o in rec.objects}
    k = 0
    while k < len(ons):
        # A release over the picked box's own place, followed by a new grasp of it, is a lost
        # (dropped) and regrasped box: one grasp (from the last close), not a placement.
        while (
            k + 1 < len(ons)
            and picks[k + 1] == picks[k]
            and _above(stream.pose[offs[k], :3], by_name[picks[k]], grasp_tolerance_m)
        ):
            k += 1
        place = _nearest(
            rec,
            where,
            stream.pose[offs[k], :3],
            exclude=picks[k],
            kind="release",
            sample=int(offs[k]),
            tolerance=place_tolerance_m,
            key="place_tolerance_m",
        )
        found.append(Grasp(int(ons[k]), int(offs[k]), picks[k], place))
        k += 1
    return found


def _above(point: np.ndarray, box: ObjectObservation, tolerance: float) -> bool:
    """True when ``point`` (3,) is over ``box``'s footprint (within ``tolerance``), at any height."""
    level = np.array([point[0], point[1], box.pose[2]])
    return float(point_box_distance(level, box)) <= tolerance


def _nearest(
    rec: Recording,
    where: str,
    point: np.ndarray,
    exclude: str | None,
    kind: str,
    sample: int,
    tolerance: float,
    key: str,
) -> str:
    """Name of the object nearest to ``point``, within ``tolerance``."""
    candidates = [o for o in rec.objects if o.name != exclude]
    if not candidates:
        raise DataError(
            f"{where} {kind} at sample {sample}: expected another object besides {exclude!r} to place it "
            f"with, received only {[o.name for o in rec.objects]}. Perceive every object on the table."
        )
    dist = np.array([float(point_box_distance(point, o)) for o in candidates])
    best = int(np.argmin(dist))
    if dist[best] > tolerance:
        raise DataError(
            f"{where} {kind} at sample {sample} has no object within {key}={tolerance:g} m: expected one "
            f"there, received the nearest, {candidates[best].name!r}, {dist[best]:.3f} m away from the "
            f"gripper at {np.round(point, 3).tolist()}. Check the object poses and the gripper channel, or "
            f"raise segmenter.{key}."
        )
    return candidates[best].name
