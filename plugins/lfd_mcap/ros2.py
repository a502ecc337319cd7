"""Reading one ROS 2 bag (MCAP, CDR messages) into a :class:`~lfd.types.Recording`.

Decoding uses ``mcap-ros2-support`` (``mcap_ros2.decoder.DecoderFactory``), imported
here only, so that ``import lfd`` and plugin registration stay cheap. The topic
conventions are documented in :mod:`lfd_mcap.source`.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError, StageUnavailableError
from lfd.types import ArmStream, ObjectObservation, Recording

POSE_TYPE = "geometry_msgs/msg/PoseStamped"
BOOL_TYPE = "std_msgs/msg/Bool"
JOINTS_TYPE = "sensor_msgs/msg/JointState"
STRING_TYPE = "std_msgs/msg/String"


def _decoder_factory() -> Any:
    try:
        from mcap_ros2.decoder import DecoderFactory
    except ImportError as exc:
        raise StageUnavailableError(
            f"Reading ROS 2 bags needs the mcap-ros2-support package: expected it to be importable, received "
            f"ImportError ({exc}). Install the ROS extra: pip install 'lfd[ros]'."
        ) from exc
    return DecoderFactory()


def _wanted(source: Any) -> list[tuple[str, str, str]]:
    """``(topic, role, expected type)`` for every topic the source is configured to read."""
    roles = {
        "left_pose_topic": POSE_TYPE,
        "right_pose_topic": POSE_TYPE,
        "left_gripper_topic": BOOL_TYPE,
        "right_gripper_topic": BOOL_TYPE,
        "joint_states_topic": JOINTS_TYPE,
        "objects_topic": STRING_TYPE,
    }
    return [(getattr(source, k), k, t) for k, t in roles.items() if getattr(source, k) is not None]


def _check_topics(path: Path, topics: dict[str, str], wanted: list[tuple[str, str, str]]) -> None:
    available = ", ".join(f"{t} ({s})" for t, s in sorted(topics.items())) or "none"
    for topic, role, expected in wanted:
        if topic not in topics:
            raise DataError(
                f"ROS 2 bag {str(path)!r} has no topic {topic!r} (source.{role}): expected a {expected} topic, "
                f"received a bag with the topics: {available}. Set source.{role} to one of those, or to null "
                "if the bag does not have it."
            )
        if topics[topic].replace("/msg/", "/") != expected.replace("/msg/", "/"):
            raise DataError(
                f"ROS 2 bag {str(path)!r}: topic {topic!r} (source.{role}) has the type {topics[topic]}: expected "
                f"{expected}, received {topics[topic]}. Point source.{role} at a {expected} topic."
            )
    if not any(role.endswith("pose_topic") for _, role, _ in wanted):
        raise DataError(
            f"ROS 2 bag {str(path)!r}: no pose topic is configured: expected source.left_pose_topic and/or "
            f"source.right_pose_topic, received both null. Set one of them; the bag has: {available}."
        )


def _hold(times: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the last sample of ``times`` at or before each of ``at`` (-1 before the first)."""
    return np.searchsorted(times, at, side="right") - 1


@contextmanager
def _fields(path: Path, topic: str, role: str, expected: str) -> Iterator[None]:
    """Decoded messages that lack the fields (or values) of ``expected``: one DataError naming bag, topic and role."""
    try:
        yield
    except DataError:  # already says what is wrong
        raise
    except (AttributeError, TypeError, ValueError, IndexError, KeyError, OverflowError, RecursionError) as exc:
        raise DataError(
            f"ROS 2 bag {str(path)!r}: the messages on {topic!r} (source.{role}) cannot be read as {expected}: "
            f"expected its fields, received messages that fail with {type(exc).__name__}: {str(exc)[:200]}. "
            f"Point source.{role} at a {expected} topic, or re-record the bag."
        ) from exc


def _times(messages: list[tuple[int, Any]]) -> np.ndarray:
    return np.array([m[0] for m in messages], dtype=np.uint64)  # MCAP log times are unsigned 64-bit nanoseconds


def read_bag(path: Path, contents: Any, source: Any) -> Recording:
    """One recording from the ROS 2 bag ``path`` as configured by ``source`` (an McapSource)."""
    from lfd.io import mcap

    factory = _decoder_factory()
    wanted = _wanted(source)
    _check_topics(path, contents.topics, wanted)
    messages: dict[str, list[tuple[int, Any]]] = {topic: [] for topic, _, _ in wanted}
    for topic, log_ns, msg in mcap.iter_decoded(path, [factory], topics=list(messages)):
        messages[topic].append((log_ns, msg))

    arms = {arm: getattr(source, f"{arm}_pose_topic") for arm in ("left", "right")}
    arms = {arm: topic for arm, topic in arms.items() if topic is not None}
    for arm, topic in arms.items():
        if not messages[topic]:
            raise DataError(
                f"ROS 2 bag {str(path)!r}: pose topic {topic!r} of the {arm} arm has no messages: expected at "
                "least one geometry_msgs/msg/PoseStamped, received 0. Record the end-effector poses, or set "
                f"source.{arm}_pose_topic=null."
            )
    t0 = min(messages[topic][0][0] for topic in arms.values())
    streams = {}
    for arm, topic in arms.items():
        ns = _times(messages[topic])
        with _fields(path, topic, f"{arm}_pose_topic", POSE_TYPE):
            pose = np.array(
                [[*_xyz(p.pose.position), *_xyz(p.pose.orientation), p.pose.orientation.w] for _, p in messages[topic]],
                dtype=np.float64,
            )
        gripper = np.zeros(len(ns), bool)
        grip_topic = getattr(source, f"{arm}_gripper_topic")
        if grip_topic is not None and messages[grip_topic]:
            with _fields(path, grip_topic, f"{arm}_gripper_topic", BOOL_TYPE):
                g_val = np.array([bool(m[1].data) for m in messages[grip_topic]])
            idx = _hold(_times(messages[grip_topic]), ns)
            gripper = np.where(idx >= 0, g_val[np.maximum(idx, 0)], False)
        joints = None
        if source.joint_states_topic is not None:
            with _fields(path, source.joint_states_topic, "joint_states_topic", JOINTS_TYPE):
                joints = _arm_joints(
                    path, messages[source.joint_states_topic], ns, getattr(source, f"{arm}_joint_prefix"), arm
                )
        streams[arm] = ArmStream(t=(ns - t0).astype(np.float64) / 1e9, pose=pose, gripper=gripper, joints=joints)
    objects: tuple[ObjectObservation, ...] = ()
    if source.objects_topic is not None:
        with _fields(path, source.objects_topic, "objects_topic", STRING_TYPE):
            objects = _objects(path, messages[source.objects_topic])
    meta = {"source": "ros2", "path": str(path), "topics": {role: topic for topic, role, _ in wanted}}
    return Recording(arms=streams, objects=objects, teacher="", name=path.name, meta=meta)


def _xyz(v: Any) -> tuple[float, float, float]:
    return float(v.x), float(v.y), float(v.z)


def _arm_joints(path: Path, messages: list[tuple[int, Any]], at_ns: np.ndarray, prefix: str, arm: str) -> np.ndarray:
    """(n, n_joints) joint angles of one arm, held from the joint-state messages."""
    names: list[str] = []
    for _, msg in messages:
        names = [n for n in msg.name if n.startswith(prefix)]
        if names:
            break
    if not names:
        seen = sorted({n for _, msg in messages for n in msg.name})
        raise DataError(
            f"ROS 2 bag {str(path)!r}: no joint of the {arm} arm in the joint states: expected names starting "
            f"with {prefix!r} (source.{arm}_joint_prefix), received the names {seen}. Set the prefix to match."
        )
    times, rows = [], []
    for log_ns, msg in messages:  # only messages that carry every joint of this arm
        position = dict(zip(msg.name, msg.position))
        if all(n in position for n in names):
            times.append(log_ns)
            rows.append([position[n] for n in names])
    if not rows:
        raise DataError(
            f"ROS 2 bag {str(path)!r}: no joint-state message carries every joint of the {arm} arm: expected the "
            f"joints {names} in one message, received none that has them all. Record complete joint states, or set "
            "source.joint_states_topic=null."
        )
    idx = np.maximum(_hold(np.array(times, dtype=np.uint64), at_ns), 0)
    return np.array(rows, dtype=np.float64)[idx]


def _objects(path: Path, messages: list[tuple[int, Any]]) -> tuple[ObjectObservation, ...]:
    if not messages:
        return ()
    text = messages[0][1].data
    try:
        objects = tuple(ObjectObservation(str(o["name"]), o["pose"], o["size"]) for o in json.loads(text))
    except (ValueError, TypeError, KeyError, RecursionError, DataError) as exc:
        raise DataError(
            f"ROS 2 bag {str(path)!r}: the objects message is not lfd's JSON list ({type(exc).__name__}: "
            f"{str(exc)[:200]}): expected "
            '[{"name": "A", "pose": [x, y, z, qx, qy, qz, qw], "size": [sx, sy, sz]}, ...], received '
            f"{repr(text)[:120]}. Publish the objects in that form, or set source.objects_topic=null."
        ) from exc
    for o in objects:
        if not (np.isfinite(o.pose).all() and np.isfinite(o.size).all()):
            raise DataError(
                f"ROS 2 bag {str(path)!r}: object {o.name!r} of the objects message is not finite: expected finite "
                f"numbers, received pose {o.pose.tolist()} and size {o.size.tolist()}. Publish finite poses and sizes."
            )
    return objects
