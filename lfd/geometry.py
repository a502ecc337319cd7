"""Poses and upright boxes on a horizontal table: compositions, yaw, distances, relations, blends.

Poses are ``(x, y, z, qx, qy, qz, qw)`` (metres, unit quaternion scalar last), as
everywhere in lfd. A box is an :class:`~lfd.types.ObjectObservation` (centre pose and
size). An object's motion from one pose to another on the table is a
:class:`PlanarMotion`: a translation plus a rotation about the world z axis (roll
and pitch noise of a perception is ignored). A box looks the same after half a
turn (a quarter turn for a square footprint), so rotations are reduced to the
smallest equivalent angle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from lfd import quaternion as quat
from lfd.errors import ParameterError
from lfd.types import ObjectObservation, StoredObject

__all__ = [
    "SQUARE_TOLERANCE_M",
    "yaw",
    "point_box_distance",
    "compose",
    "relative",
    "flat_pose",
    "box_yaw_delta",
    "PlanarMotion",
    "relation",
    "footprint_gap",
    "smoothstep",
    "min_jerk",
    "distinct_objects",
    "look_at",
]

#: A box counts as square in xy (quarter-turn symmetric) below this side difference (m): matching's size
#: tolerance, so that a camera's noise on the sides (2 mm each) does not make a square box a half-turn one.
SQUARE_TOLERANCE_M = 0.01
#: Labels without a perceived name count as one object when their sizes agree within this (m)...
SAME_SIZE_M = 1e-3
#: ...and their centres are closer than this share of the smallest side (two distinct boxes cannot be).
SAME_PLACE_SHARE = 0.5


def yaw(q: np.ndarray) -> np.ndarray:
    """Rotation about world z of scalar-last quaternions (..., 4), radians."""
    x, y, z, w = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def point_box_distance(points: np.ndarray, box: ObjectObservation) -> np.ndarray:
    """Euclidean distance from points (..., 3) to an oriented box's surface; 0 inside."""
    local = quat.rotate(quat.conjugate(box.pose[3:]), np.asarray(points, float) - box.pose[:3])
    outside = np.maximum(np.abs(local) - 0.5 * box.size, 0.0)
    return np.linalg.norm(outside, axis=-1)


def _join(position: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Positions (..., 3) and quaternions (..., 4) as poses (..., 7), their leading axes broadcast."""
    lead = np.broadcast_shapes(position.shape[:-1], q.shape[:-1])
    return np.concatenate([np.broadcast_to(position, (*lead, 3)), np.broadcast_to(q, (*lead, 4))], axis=-1)


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Poses ``a * b`` (..., 7): ``b`` given in the frame of ``a`` (either may hold many poses)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    position = a[..., :3] + quat.rotate(a[..., 3:], b[..., :3])
    return _join(position, quat.normalize(quat.multiply(a[..., 3:], b[..., 3:])))


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Poses (..., 7) of ``b`` in the frame of ``a``: ``a^-1 * b`` (either may hold many poses)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    inv = quat.conjugate(a[..., 3:])
    position = quat.rotate(inv, b[..., :3] - a[..., :3])
    return _join(position, quat.normalize(quat.multiply(inv, b[..., 3:])))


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
        """Share of the rotation a point (..., 3) follows: 1 within ``radius_m`` of the pivot, 0 beyond twice that."""
        d = np.linalg.norm(np.asarray(positions, float) - self.pivot, axis=-1)
        return smoothstep((2.0 * radius_m - d) / radius_m)


def relation(
    obj: ObjectObservation, base: ObjectObservation, height_tolerance_m: float = 0.015, gap_m: float = 0.05
) -> str:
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


def smoothstep(s: np.ndarray) -> np.ndarray:
    """``3 s^2 - 2 s^3`` on [0, 1], clipped outside; zero slope at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def min_jerk(s: np.ndarray) -> np.ndarray:
    """``10 s^3 - 15 s^4 + 6 s^5`` on [0, 1], clipped outside: zero velocity and acceleration at both ends."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def distinct_objects(
    objects: Sequence[ObjectObservation], labels: Mapping[str, str] | None = None
) -> tuple[StoredObject, ...]:
    """The distinct perceived objects behind a task's labelled ``objects``.

    Labels are grouped by ``labels`` (label -> perceived name, written by the
    segmenter: ``Task.labels``). A label missing from it joins an object of the
    same size (within ``SAME_SIZE_M``) whose centre is closer than
    ``SAME_PLACE_SHARE`` times the smallest side: two distinct boxes cannot be
    that close, while the same box seen in two recordings can.
    """
    names = dict(labels or {})
    groups: list[tuple[str, list[ObjectObservation]]] = []
    for obj in objects:
        key = names.get(obj.name)
        for gkey, members in groups:
            first = members[0]
            same_name = key is not None and gkey == key
            same_box = (
                key is None
                and names.get(first.name) is None
                and np.abs(first.size - obj.size).max() <= SAME_SIZE_M
                and np.linalg.norm(first.pose[:3] - obj.pose[:3]) < SAME_PLACE_SHARE * obj.size.min()
            )
            if same_name or same_box:
                members.append(obj)
                break
        else:
            groups.append((key if key is not None else obj.name, [obj]))
    return tuple(
        StoredObject(tuple(o.name for o in members), gkey, members[0].pose[:3].copy(), members[0].size.copy())
        for gkey, members in groups
    )


def look_at(position: Sequence[float] | np.ndarray, target: Sequence[float] | np.ndarray) -> np.ndarray:
    """The camera-to-robot transform (4, 4) of an optical frame (z forward, x right, y down) at
    ``position`` looking at ``target``, its image's up as close to the robot's +z as can be
    (its +x when the camera looks straight down)."""
    eye, at = np.asarray(position, float), np.asarray(target, float)
    z = at - eye
    if np.linalg.norm(z) < 1e-9:
        raise ParameterError(f"camera.position and camera.target are the same point {eye.tolist()}: move one.")
    z /= np.linalg.norm(z)
    world_up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x = np.cross(z, world_up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    out = np.eye(4)
    out[:3, :3] = np.column_stack([x, y, z])
    out[:3, 3] = eye
    return out
