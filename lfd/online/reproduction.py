"""Reproduction that follows the perceived objects (beyond the paper).

Plain replay of a learned trajectory only works where the objects stand
exactly where they stood in the demonstrations. Here each part of an arm's
trajectory is expressed relative to the object it works on and moved with it:

- the approach and the grasp follow the *pick* object,
- the carry blends from the pick object to the *place* object,
- the release and the retreat follow the place object,
- the very first and last samples stay where they were learned (the robot's
  home), so the arm starts and ends where it can.

An object's motion from the demonstration to the scene is a planar rigid
motion: a translation plus a rotation about the world z axis (the table is
horizontal; roll and pitch noise of a perception is ignored). A box looks the
same after half a turn (a quarter turn for a square footprint), so the
rotation is reduced to the smallest equivalent angle.

Between two consecutive action points the two motions are blended with a
smoothstep weight; the ``hold_fraction`` of each segment nearest an action
point stays rigidly attached to that point's object, so that the final
centimetres of a descent onto an object are straight. An object's rotation
turns the path only near the object (``rotation_radius_m``; farther points
are translated: a turned box must not swing the home pose); the tool turns
smoothly over the whole segment between two action points.

Where the segmenter recorded how the gripper sat on the objects at the
gripper events (``grasp_offset``, ``release_offset``), the action points are
also *pinned*: moved exactly to that offset from the perceived object, with
the correction blended like the motions. This makes the reproduction
independent of how closely the GMR trajectory passes the action points.

Everything here is numpy maths on :mod:`lfd.types`; no simulator.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from lfd import quaternion as quat
from lfd.geometry import PlanarMotion, box_yaw_delta, compose, smoothstep, yaw
from lfd.online.start import start_from
from lfd.types import Action, ActionPoint, ObjectObservation, Reproduction, Task

__all__ = [
    "ROTATION_RADIUS_M",
    "PIN_RADIUS_M",
    "arm_actions",
    "action_points",
    "pinned_pose",
    "Keyframe",
    "keyframes",
    "adapt_trajectory",
    "gripper_command",
    "active_window",
    "arm_poses",
    "reproduce",
]

#: An object's rotation turns the trajectory within this distance (m), fading out at twice it.
ROTATION_RADIUS_M = 0.15
#: The correction that pins an action point fades out over this horizontal distance (m).
PIN_RADIUS_M = 0.05


def arm_actions(task: Task, arm: str, kind: str) -> list[Action]:
    """The ``kind`` actions of ``arm`` in task order."""
    return [a for a in task.actions if a.arm == arm and a.kind == kind]


def action_points(task: Task, arm: str) -> list[ActionPoint]:
    """The segmenter's record of the arm's grasp-release pairs (``task.action_points``), or [] if they disagree."""
    points = task.action_points.get(arm, ())
    return list(points) if len(points) == len(arm_actions(task, arm, "grasp")) else []


def pinned_pose(demo: ObjectObservation, seen: ObjectObservation, offset: np.ndarray, lift: float = 0.0) -> np.ndarray:
    """Gripper pose (7,) at ``offset`` (demonstrated, in ``demo``'s table frame) from the perceived ``seen``.

    Heights count from the object's top face, where a suction gripper touches
    (or a carried box is set down): a box whose top is perceived 5 mm lower
    than in the demonstrations is gripped 5 mm lower. ``lift`` adds the height by which a
    carried box is taller than in the demonstrations (for a release on top of ``seen``).
    """
    top_shift = (float(seen.size[2]) - float(demo.size[2])) / 2.0 + lift
    frame = np.concatenate(
        [
            seen.pose[:3] + [0.0, 0.0, top_shift],
            quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), float(yaw(demo.pose[3:])) + box_yaw_delta(demo, seen)),
        ]
    )
    return compose(frame, np.asarray(offset, float))


@dataclass(frozen=True)
class Keyframe:
    """An index of the trajectory with the motion of its object and, optionally, a pinned pose (7,)."""

    index: int
    motion: PlanarMotion
    action: bool
    pin: np.ndarray | None = None


def keyframes(
    task: Task, arm: str, assignment: Mapping[str, ObjectObservation] | None, pin: bool = True
) -> list[Keyframe]:
    """The start, every action point of ``arm`` and the end, with their objects' motions.

    Start and end are the bounds of the learned trajectory's :func:`active_window`.

    ``assignment`` maps the task's labels to perceived objects; None (or a
    label missing from it) means "no motion" (plain replay). With ``pin``, an
    action point whose demonstrated gripper offset is known (the segmenter's
    ``grasp_offset`` / ``release_offset``) is pinned to that offset from the
    perceived object, whatever the learned trajectory's error there.
    """
    # The start and end keyframes bound the learned trajectory's active part: the waiting at home stays put.
    start, stop = active_window(task.arms[arm].trajectory.pose)
    demo = {o.name: o for o in task.objects}
    offsets: dict[int, np.ndarray | None] = {}
    for rec, g, r in zip(action_points(task, arm), arm_actions(task, arm, "grasp"), arm_actions(task, arm, "release")):
        offsets[g.start], offsets[r.start] = rec.grasp_offset, rec.release_offset
    keys = [Keyframe(start, PlanarMotion.identity(), False)]
    points = sorted(arm_actions(task, arm, "grasp") + arm_actions(task, arm, "release"), key=lambda a: a.start)
    carried = None  # the box the arm holds when it releases
    for action in points:
        seen = None if assignment is None else assignment.get(action.object_id)
        held, carried = carried, (action.object_id if action.kind == "grasp" else None)
        if seen is None or action.object_id not in demo:
            keys.append(Keyframe(action.start, PlanarMotion.identity(), True))
            continue
        assert assignment is not None  # seen came from it
        offset = offsets.get(action.start) if pin else None
        lift = 0.0
        if action.kind == "release" and held is not None and held in demo and held in assignment:
            lift = float(assignment[held].size[2] - demo[held].size[2])
        target = None if offset is None else pinned_pose(demo[action.object_id], seen, offset, lift)
        keys.append(Keyframe(action.start, PlanarMotion.between(demo[action.object_id], seen), True, target))
    keys.append(Keyframe(stop - 1, PlanarMotion.identity(), False))
    return keys


def _segments(keys: list[Keyframe], hold_fraction: float):
    """Per pair of consecutive keyframes: the sample slice and the blend weight (0 at the first, 1 at the second)."""
    for k0, k1 in pairwise(keys):
        if k1.index < k0.index:
            continue
        span = max(k1.index - k0.index, 1)
        lo = k0.index + (hold_fraction * span if k0.action else 0.0)
        hi = k1.index - (hold_fraction * span if k1.action else 0.0)
        index = np.arange(k0.index, k1.index + 1, dtype=float)
        yield k0, k1, slice(k0.index, k1.index + 1), smoothstep((index - lo) / max(hi - lo, 1e-9))


def adapt_trajectory(
    task: Task,
    arm: str,
    assignment: Mapping[str, ObjectObservation] | None,
    hold_fraction: float = 0.3,
    rotation_radius_m: float = ROTATION_RADIUS_M,
    pin: bool = True,
    pin_radius_m: float = PIN_RADIUS_M,
) -> np.ndarray:
    """The arm's learned poses moved with the perceived objects (see module docstring).

    Parameters
    ----------
    task : Task
    arm : str
    assignment : mapping of label to ObjectObservation, or None
        The perceived object behind each task label (:func:`lfd.online.matching.assign`).
        None: plain replay of the learned trajectory.
    hold_fraction : float in [0, 0.5]
        Share of each segment, next to an action point, that stays rigidly attached to it.
    rotation_radius_m : float
        An object's rotation turns the trajectory rigidly within this distance of
        the object, fading out at twice the distance (far points translate
        only: a turned box must not swing the arm's home around).
    pin : bool
        Pin the action points to the demonstrated gripper offsets (see :func:`keyframes`).
    pin_radius_m : float
        The pinning correction fades out over this horizontal distance from the action point.

    Returns
    -------
    ndarray, shape (m, 7)
    """
    pose = np.array(task.arms[arm].trajectory.pose, dtype=float)
    keys = keyframes(task, arm, assignment, pin)
    out = pose.copy()
    z = np.array([0.0, 0.0, 1.0])
    for k0, k1, sl, w in _segments(keys, hold_fraction):
        p = pose[sl, :3]
        g0, g1 = k0.motion.turn_share(p, rotation_radius_m), k1.motion.turn_share(p, rotation_radius_m)
        out[sl, :3] = (1.0 - w)[:, None] * k0.motion.apply(p, g0) + w[:, None] * k1.motion.apply(p, g1)
        # The tool turns over the whole segment: squeezed near the objects, it outpaced the demonstrations.
        s = smoothstep((np.arange(sl.start, sl.stop) - k0.index) / max(k1.index - k0.index, 1))
        angle = (1.0 - s) * k0.motion.angle + s * k1.motion.angle
        out[sl, 3:] = quat.normalize(quat.multiply(quat.from_axis_angle(z, angle), pose[sl, 3:]))
    # Each pinned action point gets the correction that puts it exactly on its target. It fades out with
    # the horizontal distance from the point (within its two segments), so that it bends the final
    # descent onto an object, not the sideways moves before it (a uniform shift would drag a carried
    # box across the place box).
    fixed = out.copy()
    for k, key in enumerate(keys):
        if key.pin is None:
            continue
        lo, hi = keys[max(k - 1, 0)].index, keys[min(k + 1, len(keys) - 1)].index
        sl = slice(lo, hi + 1)
        d = np.linalg.norm(out[sl, :2] - out[key.index, :2], axis=1)
        v = smoothstep(1.0 - d / pin_radius_m)[:, None]
        fixed[sl, :3] += v * (key.pin[:3] - out[key.index, :3])
        dq = quat.multiply(key.pin[3:], quat.conjugate(out[key.index, 3:]))
        dq = dq if dq[3] >= 0 else -dq
        blend = quat.normalize((1.0 - v) * np.array([0.0, 0.0, 0.0, 1.0]) + v * dq)
        fixed[sl, 3:] = quat.normalize(quat.multiply(blend, fixed[sl, 3:]))
    return fixed


def gripper_command(task: Task, arm: str) -> np.ndarray:
    """Closed (True) from each grasp point up to (not including) its release point, (m,) bool."""
    m = len(task.arms[arm].trajectory.t)
    closed = np.zeros(m, bool)
    for grasp, release in zip(arm_actions(task, arm, "grasp"), arm_actions(task, arm, "release")):
        closed[grasp.start : release.start] = True
    return closed


def active_window(pose: np.ndarray, still_m: float = 0.005, margin: int = 2) -> tuple[int, int]:
    """Samples ``[start, stop)`` of a trajectory (m, 7) between leaving its first and reaching its last position.

    Each arm's learned trajectory spans the whole demonstration session,
    including the time it waited while the other arm worked.
    """
    moved = np.linalg.norm(pose[:, :3] - pose[0, :3], axis=1) > still_m
    unsettled = np.linalg.norm(pose[:, :3] - pose[-1, :3], axis=1) > still_m
    if not moved.any() or not unsettled.any():
        return 0, len(pose)
    start = max(int(np.argmax(moved)) - margin, 0)
    stop = min(len(pose) - int(np.argmax(unsettled[::-1])) + margin, len(pose))
    return start, max(stop, start + 1)


def arm_poses(
    task: Task,
    arm: str,
    assignment: Mapping[str, ObjectObservation] | None,
    hold_fraction: float = 0.3,
    pin: bool = True,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """One arm's reproduction (m, 7) on the perceived objects, from ``start`` (None: the learned start).

    A task-parameterised model (``gmm=tpgmm``) is reproduced in the scene's frames
    (:func:`lfd.learning.tp.reproduce_in_scene`); any other is the learned trajectory moved
    with the objects (:func:`adapt_trajectory`), then bent to begin at ``start``.
    """
    from lfd.learning.tp import FramedMixture, reproduce_in_scene

    model, learned = task.arms[arm].model, task.arms[arm].trajectory
    if assignment is not None and isinstance(model, FramedMixture) and model.frame_names:
        points = task.action_points.get(arm, ()) if pin else ()
        return np.asarray(reproduce_in_scene(model, learned.t, start, dict(assignment), points, arm).pose, float)
    pose = adapt_trajectory(task, arm, assignment, hold_fraction, pin=pin)
    if start is None:
        return pose
    keys = keyframes(task, arm, None, pin=False)  # bent from the start up to the first action point
    return start_from(pose, start, keys[0].index, keys[1].index if len(keys) > 2 else keys[-1].index)


def reproduce(
    task: Task,
    assignment: Mapping[str, ObjectObservation],
    adapt: bool = True,
    hold_fraction: float = 0.3,
    pin: bool = True,
    start: Mapping[str, np.ndarray] | None = None,
) -> Reproduction:
    """Build the reproduction of every arm of ``task`` on the perceived objects (``adapt=False``: plain replay).

    ``start`` maps an arm to the robot's current pose (7,), where its reproduction begins.
    """
    order = tuple(dict.fromkeys(a.arm for a in task.actions if a.arm in task.arms))
    order += tuple(arm for arm in task.arms if arm not in order)
    seen, begin = assignment if adapt else None, dict(start or {})
    poses = {arm: arm_poses(task, arm, seen, hold_fraction, pin, begin.get(arm)) for arm in order}
    return Reproduction(
        t={arm: np.asarray(task.arms[arm].trajectory.t, float) for arm in order},
        pose=poses,
        gripper={arm: gripper_command(task, arm) for arm in order},
        arm_order=order,
        assignment=dict(assignment),
        adapted=adapt,
        window={arm: active_window(poses[arm]) for arm in order},
    )
