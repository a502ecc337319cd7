"""The fields lfd reads from ROS 2 messages (as decoded by mcap-ros2-support: attribute access).

Poses: ``geometry_msgs/msg/PoseStamped``, ``PoseWithCovarianceStamped``, ``TransformStamped``,
``nav_msgs/msg/Odometry`` (and ``tf2_msgs/msg/TFMessage`` through :mod:`lfd_mcap.tf`).
Grippers: ``std_msgs/msg/Bool``, ``sensor_msgs/msg/JointState``, ``control_msgs/msg/GripperCommand``.
Objects: ``vision_msgs/msg/Detection3DArray`` and lfd's JSON ``std_msgs/msg/String``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from lfd.errors import DataError
from lfd.types import ObjectObservation

POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
TRANSFORM = "geometry_msgs/msg/TransformStamped"
ODOMETRY = "nav_msgs/msg/Odometry"
TF = "tf2_msgs/msg/TFMessage"
POSE_TYPES = (POSE_STAMPED, POSE_COV, TRANSFORM, ODOMETRY, TF)
BOOL = "std_msgs/msg/Bool"
JOINTS = "sensor_msgs/msg/JointState"
GRIPPER_COMMAND = "control_msgs/msg/GripperCommand"
GRIPPER_TYPES = (BOOL, JOINTS, GRIPPER_COMMAND)
STRING = "std_msgs/msg/String"
DETECTIONS = "vision_msgs/msg/Detection3DArray"
OBJECT_TYPES = (DETECTIONS, STRING)


def norm(type_: str) -> str:
    """``pkg/msg/Name`` and ``pkg/Name`` are one type."""
    return type_.replace("/msg/", "/")


def stamp_ns(header: Any) -> int:
    """``header.stamp`` in integer nanoseconds (a float of epoch seconds would lose the microseconds)."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


class Clock:
    """Seconds since an origin, from integer nanoseconds: one origin for header stamps, one for log times."""

    def __init__(self, use_header: bool, header_origin_ns: int, log_origin_ns: int) -> None:
        self.use_header, self.header0, self.log0 = use_header, header_origin_ns, log_origin_ns
        self.offset_s = 0.0  # header time minus log time, for messages without a stamp (set from the poses)

    def log(self, log_ns: int) -> float:
        return (int(log_ns) - self.log0) / 1e9

    def header(self, header: Any) -> float:
        return (stamp_ns(header) - self.header0) / 1e9

    def of(self, log_ns: int, header: Any = None) -> float:
        """The message's time on the chosen base: ``header.stamp``, or (no header, a zero stamp) its log time
        shifted onto the header clock by :attr:`offset_s`."""
        if not self.use_header:
            return self.log(log_ns)
        if header is not None and stamp_ns(header):
            return self.header(header)
        return self.log(log_ns) + self.offset_s


def _xyz(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def _pose(p: Any) -> list[float]:
    return [*_xyz(p.position), *_xyz(p.orientation), float(p.orientation.w)]


def transform_pose(tr: Any) -> np.ndarray:
    return np.array([*_xyz(tr.translation), *_xyz(tr.rotation), float(tr.rotation.w)])


def pose_of(msg: Any, type_: str) -> tuple[Any, str, list[float], str]:
    """``(header, frame_id, pose (7,), child_frame_id)`` of one pose message."""
    t = norm(type_)
    if t == norm(POSE_STAMPED):
        return msg.header, msg.header.frame_id, _pose(msg.pose), ""
    if t in (norm(POSE_COV), norm(ODOMETRY)):
        return msg.header, msg.header.frame_id, _pose(msg.pose.pose), getattr(msg, "child_frame_id", "")
    if t == norm(TRANSFORM):
        return msg.header, msg.header.frame_id, list(transform_pose(msg.transform)), msg.child_frame_id
    raise DataError(f"unsupported pose message type {type_}: expected one of {list(POSE_TYPES)}")


@contextmanager
def fields(where: str, topic: str, role: str, expected: str) -> Iterator[None]:
    """Decoded messages that lack the fields (or values) of ``expected``: one DataError naming bag, topic and role."""
    try:
        yield
    except DataError:  # already says what is wrong
        raise
    except (AttributeError, TypeError, ValueError, IndexError, KeyError, OverflowError, RecursionError) as exc:
        raise DataError(
            f"ROS 2 bag {where!r}: the messages on {topic!r} (source.{role}) cannot be read as {expected}: "
            f"expected its fields, received messages that fail with {type(exc).__name__}: {str(exc)[:200]}. "
            f"Point source.{role} at a {expected} topic, or re-record the bag."
        ) from exc


def gripper_series(
    where: str, topic: str, cfg: dict, messages: list, type_: str, clock: Clock
) -> tuple[np.ndarray, np.ndarray]:
    """Times (k,) and gripping (k,) bool of a gripper topic (see the module docstring for the types).

    Messages without a header (Bool, GripperCommand) are timed by their log time (:meth:`Clock.of`).
    """
    role = cfg["role"]["gripper_topic"]
    t = norm(type_)
    with fields(where, topic, role, type_):
        if t == norm(BOOL):
            return np.array([clock.of(m[0]) for m in messages]), np.array([bool(m[1].data) for m in messages])
        threshold = float(cfg["gripper_threshold"])
        if t == norm(GRIPPER_COMMAND):
            positions = np.array([float(m[1].position) for m in messages])
            return np.array([clock.of(m[0]) for m in messages]), positions <= threshold
        joint = cfg["gripper_joint"]
        names = sorted({n for _, m in messages for n in m.name})
        if not joint or joint not in names:
            raise DataError(
                f"ROS 2 bag {where!r}: the gripper topic {topic!r} is a sensor_msgs/JointState: expected "
                f"source.{role.split('.')[0]}.gripper_joint to name its finger joint, received {joint!r}; the "
                f"joints are {names}. Set gripper_joint to one of them (and gripper_threshold to the width at "
                "or below which it grips)."
            )
        times, closed = [], []
        for log_ns, m in messages:
            if joint in m.name:
                times.append(clock.of(log_ns, m.header))
                closed.append(float(m.position[list(m.name).index(joint)]) <= threshold)
        return np.array(times), np.array(closed, bool)


def arm_joints(where: str, messages: list, at: np.ndarray, prefix: str, arm: str, clock: Clock) -> np.ndarray:
    """(n, n_joints) joint angles of one arm at the times ``at``, held from the joint-state messages."""
    names: list[str] = []
    for _, msg in messages:
        names = [n for n in msg.name if n.startswith(prefix)]
        if names:
            break
    if not names:
        seen = sorted({n for _, msg in messages for n in msg.name})
        raise DataError(
            f"ROS 2 bag {where!r}: no joint of the {arm} arm in the joint states: expected names starting "
            f"with {prefix!r} (source.{arm}.joint_prefix), received the names {seen}. Set the prefix to match."
        )
    times, rows = [], []
    for log_ns, msg in messages:  # only messages that carry every joint of this arm
        position = dict(zip(msg.name, msg.position))
        if all(n in position for n in names):
            times.append(clock.of(log_ns, msg.header))
            rows.append([position[n] for n in names])
    if not rows:
        raise DataError(
            f"ROS 2 bag {where!r}: no joint-state message carries every joint of the {arm} arm: expected the "
            f"joints {names} in one message, received none that has them all. Record complete joint states, or set "
            "source.joint_states_topic=null."
        )
    idx = np.maximum(np.searchsorted(np.array(times), at, side="right") - 1, 0)
    return np.array(rows, dtype=np.float64)[idx]


def _json_objects(where: str, text: str) -> tuple[ObjectObservation, ...]:
    try:
        objects = tuple(ObjectObservation(str(o["name"]), o["pose"], o["size"]) for o in json.loads(text))
    except (ValueError, TypeError, KeyError, RecursionError, DataError) as exc:
        raise DataError(
            f"ROS 2 bag {where!r}: the objects message is not lfd's JSON list ({type(exc).__name__}: "
            f"{str(exc)[:200]}): expected "
            '[{"name": "A", "pose": [x, y, z, qx, qy, qz, qw], "size": [sx, sy, sz]}, ...], received '
            f"{repr(text)[:120]}. Publish the objects in that form, or set source.objects_topic=null."
        ) from exc
    return objects


def objects_of(where: str, topic: str, messages: list, type_: str) -> tuple[tuple[ObjectObservation, ...], str]:
    """The objects of the first message (of the first with detections) and their frame."""
    if not messages:
        return (), ""
    if norm(type_) == norm(STRING):
        with fields(where, topic, "objects_topic", STRING):
            text = messages[0][1].data
        objects, frame = _json_objects(where, text), ""
    else:
        with fields(where, topic, "objects_topic", DETECTIONS):
            msg = next((m for _, m in messages if len(m.detections)), messages[0][1])
            objects = tuple(
                ObjectObservation(
                    str(d.id or (d.results[0].hypothesis.class_id if d.results else f"object_{k}")),
                    np.array(_pose(d.bbox.center)),
                    np.array(_xyz(d.bbox.size)),
                )
                for k, d in enumerate(msg.detections)
            )
            frame = msg.header.frame_id
    for o in objects:
        if not (np.isfinite(o.pose).all() and np.isfinite(o.size).all()):
            raise DataError(
                f"ROS 2 bag {where!r}: object {o.name!r} of the objects message is not finite: expected finite "
                f"numbers, received pose {o.pose.tolist()} and size {o.size.tolist()}. Publish finite poses and sizes."
            )
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise DataError(
            f"ROS 2 bag {where!r}: the objects on {topic!r} repeat a name ({names}): expected one object per name. "
            "Give each detection its own id."
        )
    return objects, frame
