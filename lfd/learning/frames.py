"""Task frames of a demonstration (the arm's start, the objects each grasp uses) and their affine maps.

A task-parameterised GMM (``gmm=tpgmm``) sees each demonstration from several frames: the arm's
start pose and, per grasp k, the picked object (``<arm>_pick_<k>``) and the object it is placed on or
next to (``<arm>_place_<k>``), as :mod:`lfd_gripper` labels them: at a close the object nearest to
the gripper, at the following open the nearest other one. Objects are in their table frames
(:func:`lfd.geometry.flat_pose`: the rotation about the vertical only).

A frame ``(p, q)`` maps a sample ``x = [t, position, quaternion]`` (8,) seen from it to the world by
``x = A x_local + b`` (:func:`lfd.maths.tp.affine`, re-exported here).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from lfd.errors import DataError
from lfd.geometry import flat_pose, point_box_distance
from lfd.learning.conditioning import from_tangent, to_tangent
from lfd.maths.tp import affine
from lfd.types import Recording, Selection

#: what FramedGMM.fit_frames takes beside X: rows per demonstration, frames (N, F, 7), the frames' names
Framed = tuple[list[int], np.ndarray, tuple[str, ...]]

__all__ = [
    "Framed",
    "WORLD",
    "PIN_FADE",
    "frame_names",
    "demonstration_frames",
    "selection_frames",
    "affine",
    "to_frame",
    "pinned",
]

#: the robot's base frame: what stays put in it across demonstrations (a common goal) stays put in a new scene
WORLD = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
#: a pinned pose's correction fades over this share of the motion on either side (squared-exponential)
PIN_FADE = 0.08


def frame_names(arm: str, n_grasps: int) -> tuple[str, ...]:
    """``("start", "<arm>_pick_1", "<arm>_place_1", ...)``: the frames of an arm with ``n_grasps`` grasps."""
    return ("start", "world", *(f"{arm}_{kind}_{k}" for k in range(1, n_grasps + 1) for kind in ("pick", "place")))


def demonstration_frames(rec: Recording, arm: str) -> np.ndarray:
    """The frames (F, 7) of one recording's arm: its start pose, then per grasp the pick and place objects.

    The second frame is the world (the robot's base, :data:`WORLD`); only these two where the recording has
    no perceived object or no gripper event (F = 2).
    """
    stream = rec.arms[arm]
    frames = [np.asarray(stream.pose[0], dtype=np.float64), WORLD]
    grip = np.asarray(stream.gripper, dtype=int)
    ons, offs = np.flatnonzero(np.diff(grip) == 1) + 1, np.flatnonzero(np.diff(grip) == -1) + 1
    if not rec.objects or len(ons) == 0 or len(ons) != len(offs) or len(rec.objects) < 2:
        return np.asarray(frames)
    for on, off in zip(ons, offs):
        pick = min(rec.objects, key=lambda o: float(point_box_distance(stream.pose[on, :3], o)))
        place = min(
            (o for o in rec.objects if o.name != pick.name),
            key=lambda o: float(point_box_distance(stream.pose[off, :3], o)),
        )
        frames += [flat_pose(pick.pose), flat_pose(place.pose)]
    return np.asarray(frames)


def selection_frames(
    recordings: Sequence[Recording], arm: str, recording_ids: Sequence[int], selection: Selection
) -> Framed:
    """What :meth:`lfd.stages.FramedGMM.fit_frames` needs beside ``X``: per selected demonstration its rows,
    its frames (N, F, 7) and the frames' names; ``selection`` indexes ``recording_ids`` (indices in ``recordings``).

    Every selected demonstration must have the same frames (the same number of grasps, or none).
    """
    recs = [recordings[recording_ids[i]] for i in selection.selected]
    frames = [demonstration_frames(rec, arm) for rec in recs]
    counts = {len(f) for f in frames}
    if len(counts) > 1:
        listing = ", ".join(f"{rec.name!r}: {(len(f) - 2) // 2}" for rec, f in zip(recs, frames))
        raise DataError(
            f"gmm=tpgmm sees each demonstration of arm {arm!r} from its start and its grasps' objects: expected "
            f"the same number of grasps (with perceived objects) in every selected demonstration, received {listing}. "
            "Leave out the demonstrations that differ, or use another gmm."
        )
    return [len(selection.t)] * len(recs), np.asarray(frames), frame_names(arm, (len(frames[0]) - 2) // 2)


def to_frame(X: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Samples ``X`` (n, 8) ``[t, pose]`` seen from ``frame`` (7,): ``A^T (x - b)``, (n, 8)."""
    A, b = affine(frame)
    return (np.asarray(X, dtype=np.float64) - b) @ A


def pinned(pose: np.ndarray, pins: Mapping[int, np.ndarray] | Sequence[tuple[int, np.ndarray]]) -> np.ndarray:
    """``pose`` (n, 7) bent smoothly so that it passes exactly through each pin ``index -> pose (7,)``.

    The pins' deviations (tangent: position, rotation vector) are interpolated by a squared-exponential
    kernel in phase (width :data:`PIN_FADE`), exact at every pin and fading away from them.
    """
    pose = np.asarray(pose, dtype=np.float64)
    items = sorted(dict(pins).items())
    if not items:
        return pose.copy()
    idx = np.array([i for i, _ in items], dtype=int)
    if idx.min() < 0 or idx.max() >= len(pose):
        raise DataError(
            f"pinned: pin indices must index the trajectory's {len(pose)} samples, received {idx.tolist()}. "
            "Pass the action points' sample indices (ActionPoint.grasp, .release)."
        )
    targets = np.array([np.asarray(p, dtype=np.float64) for _, p in items])
    dev = to_tangent(pose[idx], targets[None])[0]  # (P, 6)
    u = np.linspace(0.0, 1.0, len(pose))
    kern = np.exp(-0.5 * ((u[:, None] - u[idx][None, :]) / PIN_FADE) ** 2)  # (n, P)
    weights = np.linalg.solve(kern[idx] + 1e-9 * np.eye(len(idx)), dev)  # (P, 6)
    return from_tangent(pose, kern @ weights)
