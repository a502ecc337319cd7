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
turns the trajectory only near the object (``rotation_radius_m``): farther
points are translated, so that a turned box does not swing the home pose.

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

import numpy as np

from lfd import quaternion as quat
from lfd.types import Action, ObjectObservation, Task

#: A box counts as square in xy (quarter-turn symmetric) below this side difference (m).
SQUARE_TOLERANCE_M = 1e-3
#: An object's rotation turns the trajectory within this distance (m), fading out at twice it.
ROTATION_RADIUS_M = 0.15
#: The correction that pins an action point fades out over this horizontal distance (m).
PIN_RADIUS_M = 0.05


# --------------------------------------------------------------------------- geometry
def yaw(q: np.ndarray) -> np.ndarray:
    """Rotation about world z of scalar-last quaternions (..., 4), radians."""
    x, y, z, w = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def point_box_distance(points: np.ndarray, box: ObjectObservation) -> np.ndarray:
    """Euclidean distance from points (..., 3) to an oriented box's surface; 0 inside."""
    local = quat.rotate(quat.conjugate(box.pose[3:]), np.asarray(points, float) - box.pose[:3])
    outside = np.maximum(np.abs(local) - 0.5 * box.size, 0.0)
    return np.linalg.norm(outside, axis=-1)


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose ``a * b`` (7,) of pose ``b`` given in the frame of pose ``a``."""
    return np.concatenate([a[:3] + quat.rotate(a[3:], b[:3]), quat.normalize(quat.multiply(a[3:], b[3:]))])


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose (7,) of ``b`` in the frame of ``a``: ``a^-1 * b``."""
    inv = quat.conjugate(a[3:])
    return np.concatenate([quat.rotate(inv, b[:3] - a[:3]), quat.normalize(quat.multiply(inv, b[3:]))])


def flat_pose(pose: np.ndarray) -> np.ndarray:
    """The pose (7,) with its orientation reduced to the rotation about world z (a box's table frame)."""
    return np.concatenate([pose[:3], quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), float(yaw(pose[3:])))])


def box_yaw_delta(demo: ObjectObservation, seen: ObjectObservation) -> float:
    """Smallest rotation about z (rad) taking the demonstrated box onto the perceived one."""
    period = np.pi / 2 if abs(demo.size[0] - demo.size[1]) < SQUARE_TOLERANCE_M else np.pi
    delta = float(yaw(seen.pose[3:]) - yaw(demo.pose[3:]))
    return (delta + period / 2) % period - period / 2


@dataclass(frozen=True)
class PlanarMotion:
    """Rotate by ``angle`` (rad) about the vertical through ``pivot`` (3,), then move ``pivot`` to ``target`` (3,)."""

    pivot: np.ndarray
    target: np.ndarray
    angle: float

    @classmethod
    def identity(cls) -> PlanarMotion:
        return cls(np.zeros(3), np.zeros(3), 0.0)

    @classmethod
    def between(cls, demo: ObjectObservation, seen: ObjectObservation) -> PlanarMotion:
        """The motion of an object from its demonstrated to its perceived pose."""
        return cls(demo.pose[:3].copy(), seen.pose[:3].copy(), box_yaw_delta(demo, seen))

    def apply(self, positions: np.ndarray, turn: np.ndarray | float = 1.0) -> np.ndarray:
        """Moved positions (..., 3); ``turn`` (...,) scales the rotation per point (1 = rigid)."""
        rot = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), self.angle * np.asarray(turn, float))
        return self.target + quat.rotate(rot, np.asarray(positions, float) - self.pivot)

    def turn_share(self, positions: np.ndarray, radius_m: float) -> np.ndarray:
        """How much of the rotation a point (..., 3) follows: 1 within ``radius_m`` of the pivot, 0 beyond twice that."""
        d = np.linalg.norm(np.asarray(positions, float) - self.pivot, axis=-1)
        return smoothstep((2.0 * radius_m - d) / radius_m)


def relation(obj: ObjectObservation, base: ObjectObservation, height_tolerance_m: float = 0.015,
             gap_m: float = 0.05) -> str:
    """How an upright box ``obj`` stands relative to the upright box ``base``.

    Returns ``"on"`` when ``obj``'s bottom is within ``height_tolerance_m`` of
    ``base``'s top and its centre is over ``base``'s footprint; ``"next_to"`` when
    both bottoms are level (same tolerance) and the footprints are at most
    ``gap_m`` apart; ``"apart"`` otherwise.
    """
    bottom, top = obj.pose[2] - obj.size[2] / 2, base.pose[2] + base.size[2] / 2
    base_bottom = base.pose[2] - base.size[2] / 2
    centre = quat.rotate(quat.conjugate(base.pose[3:]), obj.pose[:3] - base.pose[:3])
    if abs(bottom - top) <= height_tolerance_m and np.all(np.abs(centre[:2]) <= base.size[:2] / 2):
        return "on"
    if abs(bottom - base_bottom) <= height_tolerance_m and footprint_gap(obj, base) <= gap_m:
        return "next_to"
    return "apart"


def footprint_gap(obj: ObjectObservation, base: ObjectObservation) -> float:
    """Approximate horizontal gap (m) between two upright boxes' footprints (0 when they touch)."""
    # Sample obj's footprint outline (corners, edge midpoints) at base's mid-height: only xy counts.
    u = np.array([[sx, sy, 0.0] for sx in (-0.5, 0.0, 0.5) for sy in (-0.5, 0.0, 0.5)]) * obj.size
    points = obj.pose[:3] + quat.rotate(obj.pose[3:], u)
    points[:, 2] = base.pose[2]
    return float(point_box_distance(points, base).min())


# --------------------------------------------------------------------------- adaptation
def smoothstep(s: np.ndarray) -> np.ndarray:
    """``3 s^2 - 2 s^3`` on [0, 1], clipped outside; zero slope at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def arm_actions(task: Task, arm: str, kind: str) -> list[Action]:
    """The ``kind`` actions of ``arm`` in task order."""
    return [a for a in task.actions if a.arm == arm and a.kind == kind]


def action_points(task: Task, arm: str) -> list[dict]:
    """The segmenter's record of the arm's grasp-release pairs (``provenance["action_points"]``), or []."""
    points = (task.provenance.get("action_points") or {}).get(arm) or []
    return list(points) if len(points) == len(arm_actions(task, arm, "grasp")) else []


def pinned_pose(demo: ObjectObservation, seen: ObjectObservation, offset: np.ndarray,
                lift: float = 0.0) -> np.ndarray:
    """Gripper pose (7,) at ``offset`` (demonstrated, in ``demo``'s table frame) from the perceived ``seen``.

    Heights count from the object's top face, where a suction gripper touches
    (or a carried box is set down): a box whose top is perceived 5 mm lower
    than in the demonstrations is gripped 5 mm lower. ``lift`` adds the height by which a
    carried box is taller than in the demonstrations (for a release on top of ``seen``).
    """
    top_shift = (float(seen.size[2]) - float(demo.size[2])) / 2.0 + lift
    frame = np.concatenate([seen.pose[:3] + [0.0, 0.0, top_shift], quat.from_axis_angle(
        np.array([0.0, 0.0, 1.0]), float(yaw(demo.pose[3:])) + box_yaw_delta(demo, seen))])
    return compose(frame, np.asarray(offset, float))


@dataclass(frozen=True)
class Keyframe:
    """An index of the trajectory with the motion of its object and, optionally, a pinned pose (7,)."""

    index: int
    motion: PlanarMotion
    action: bool
    pin: np.ndarray | None = None


def keyframes(task: Task, arm: str, assignment: Mapping[str, ObjectObservation] | None,
              pin: bool = True) -> list[Keyframe]:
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
    offsets = {}
    for rec, g, r in zip(action_points(task, arm), arm_actions(task, arm, "grasp"), arm_actions(task, arm, "release")):
        offsets[g.start], offsets[r.start] = rec.get("grasp_offset"), rec.get("release_offset")
    keys = [Keyframe(start, PlanarMotion.identity(), False)]
    points = sorted(arm_actions(task, arm, "grasp") + arm_actions(task, arm, "release"), key=lambda a: a.start)
    carried = None  # the box the arm holds when it releases
    for action in points:
        seen = None if assignment is None else assignment.get(action.object_id)
        held, carried = carried, (action.object_id if action.kind == "grasp" else None)
        if seen is None or action.object_id not in demo:
            keys.append(Keyframe(action.start, PlanarMotion.identity(), True))
            continue
        offset = offsets.get(action.start) if pin else None
        lift = 0.0
        if action.kind == "release" and held in demo and held in assignment:
            lift = float(assignment[held].size[2] - demo[held].size[2])
        target = None if offset is None else pinned_pose(demo[action.object_id], seen, offset, lift)
        keys.append(Keyframe(action.start, PlanarMotion.between(demo[action.object_id], seen), True, target))
    keys.append(Keyframe(stop - 1, PlanarMotion.identity(), False))
    return keys


def _segments(keys: list[Keyframe], hold_fraction: float):
    """Per pair of consecutive keyframes: the sample slice and the blend weight (0 at the first, 1 at the second)."""
    for k0, k1 in zip(keys[:-1], keys[1:]):
        if k1.index < k0.index:
            continue
        span = max(k1.index - k0.index, 1)
        lo = k0.index + (hold_fraction * span if k0.action else 0.0)
        hi = k1.index - (hold_fraction * span if k1.action else 0.0)
        index = np.arange(k0.index, k1.index + 1, dtype=float)
        yield k0, k1, slice(k0.index, k1.index + 1), smoothstep((index - lo) / max(hi - lo, 1e-9))


def adapt_trajectory(task: Task, arm: str, assignment: Mapping[str, ObjectObservation] | None,
                     hold_fraction: float = 0.3, rotation_radius_m: float = ROTATION_RADIUS_M,
                     pin: bool = True, pin_radius_m: float = PIN_RADIUS_M) -> np.ndarray:
    """The arm's learned poses moved with the perceived objects (see module docstring).

    Parameters
    ----------
    task : Task
    arm : str
    assignment : mapping of label to ObjectObservation, or None
        The perceived object behind each task label (:func:`lfd.matching.assign`).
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
        angle = (1.0 - w) * g0 * k0.motion.angle + w * g1 * k1.motion.angle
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
        closed[grasp.start:release.start] = True
    return closed


@dataclass(frozen=True)
class Reproduction:
    """What an executor plays: per arm, poses and gripper commands on the learned time base.

    Attributes
    ----------
    t : dict of str to ndarray, shape (m,)
    pose : dict of str to ndarray, shape (m, 7)
    gripper : dict of str to ndarray of bool, shape (m,)
    arm_order : tuple of str
        The arms in the order they act (from the task's action sequence).
    assignment : dict of str to ObjectObservation
        The perceived object behind each task label.
    adapted : bool
    window : dict of str to (int, int)
        The arm's active samples ``[start, stop)`` (:func:`active_window`): the arms
        act one after the other, so the waiting at home is not played.
    """

    t: dict[str, np.ndarray]
    pose: dict[str, np.ndarray]
    gripper: dict[str, np.ndarray]
    arm_order: tuple[str, ...]
    assignment: dict[str, ObjectObservation]
    adapted: bool
    window: dict[str, tuple[int, int]]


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


def reproduce(task: Task, assignment: Mapping[str, ObjectObservation], adapt: bool = True,
              hold_fraction: float = 0.3, pin: bool = True) -> Reproduction:
    """Build the reproduction of every arm of ``task`` on the perceived objects (``adapt=False``: plain replay)."""
    order = tuple(dict.fromkeys(a.arm for a in task.actions if a.arm in task.arms))
    order += tuple(arm for arm in task.arms if arm not in order)
    poses = {arm: adapt_trajectory(task, arm, assignment if adapt else None, hold_fraction, pin=pin) for arm in order}
    return Reproduction(
        t={arm: np.asarray(task.arms[arm].trajectory.t, float) for arm in order},
        pose=poses,
        gripper={arm: gripper_command(task, arm) for arm in order},
        arm_order=order,
        assignment=dict(assignment),
        adapted=adapt,
        window={arm: active_window(poses[arm]) for arm in order},
    )


# --------------------------------------------------------------------------- outcome
@dataclass(frozen=True)
class Placement:
    """One grasp-release of a task and what it did in the demonstration.

    Attributes
    ----------
    arm, pick, place : str
        The arm and the labels of the picked and the place object.
    grasp, release : int
        Indices of the action points on the arm's learned trajectory.
    relation : str
        ``"on"``, ``"next_to"`` or ``"apart"`` (:func:`relation`): how the
        picked object stood relative to the place object once released.
    offset : ndarray, shape (7,)
        The released object's pose in the place object's frame.
    """

    arm: str
    pick: str
    place: str
    grasp: int
    release: int
    relation: str
    offset: np.ndarray


def released_pose(pose: np.ndarray, grasp: int, release: int, picked: np.ndarray) -> np.ndarray:
    """Where a rigidly held object is at ``release``, given the gripper poses (m, 7) and its pose at ``grasp`` (7,)."""
    return compose(pose[release], relative(pose[grasp], picked))


def placements(task: Task, height_tolerance_m: float = 0.015, gap_m: float = 0.05) -> list[Placement]:
    """The demonstrated placements of ``task``, in action order.

    Relation and offset come from the recordings when the segmenter recorded
    them (``provenance["action_points"]``: ``relation``, ``placed_offset``);
    otherwise they are predicted from the learned trajectory and objects.
    """
    demo = {o.name: o for o in task.objects}
    out = []
    for arm in dict.fromkeys(a.arm for a in task.actions):
        pose = task.arms[arm].trajectory.pose
        grasps, releases = arm_actions(task, arm, "grasp"), arm_actions(task, arm, "release")
        records = action_points(task, arm) or [{}] * len(grasps)
        for grasp, release, rec in zip(grasps, releases, records):
            pick, place = demo[grasp.object_id], demo[release.object_id]
            if "relation" in rec and "placed_offset" in rec:
                rel, offset = str(rec["relation"]), np.asarray(rec["placed_offset"], float)
            else:
                end = released_pose(pose, grasp.start, release.start, pick.pose)
                rel = relation(ObjectObservation(pick.name, end, pick.size), place, height_tolerance_m, gap_m)
                offset = relative(flat_pose(place.pose), end)
            out.append(Placement(arm, pick.name, place.name, grasp.start, release.start, rel, offset))
    return out
