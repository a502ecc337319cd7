"""``source.cloud_topic``: a recording's objects perceived in the bag's first camera message.

The first message on ``source.cloud_topic`` (``sensor_msgs/msg/PointCloud2``, or a depth
``sensor_msgs/msg/Image`` with the bag's ``CameraInfo``: the one of the image's namespace, else the
first) is the scene at the start of the demonstration, as the paper's acquisition stores "the pose
and dimensions of every object in the field of view". Its points (decoded by :mod:`lfd.io.ros_cloud`)
are placed in the recording's base frame by the bag's ``/tf_static`` and ``/tf`` (from the base frame
to the message's ``header.frame_id``; taken as they are when that frame is the base frame or empty),
then handed to the configured perception (``source.perception``, ``${perception}``: one that reads
clouds, ``perception=rgbd``), built through the registry as the simulated teachers build theirs.
Only that one message is decoded, however long the bag.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.errors import DataError
from lfd.io.ros_cloud import CLOUD, IMAGE, INFO, cloud_points, depth_points
from lfd.types import ObjectObservation
from lfd_mcap import messages as msgs
from lfd_mcap import sqlite

__all__ = ["CLOUD_TYPES", "cloud_objects", "build_perception"]

CLOUD_TYPES = (CLOUD, IMAGE)


def build_perception(node: dict | None, where: str) -> Any:
    """The perception stage of ``source.perception`` (a config node), which must read clouds."""
    from lfd.plugins import create

    params = dict(node or {"name": "rgbd"})
    name = params.pop("name", "rgbd")
    stage = create("perception", str(name), **params)
    if not getattr(stage, "needs_cloud", False):
        raise DataError(
            f"{where}: source.cloud_topic gives the recording's objects from a cloud, but perception={name} does not "
            "look at one: expected a perception that finds objects in points, received one that does not. Add "
            "perception=rgbd (or set source.cloud_topic=null)."
        )
    return stage


def _first(bag: Any, topic: str) -> tuple[int, Any] | None:
    """The first ``(log ns, message)`` of ``topic`` over the bag's files (only it is decoded)."""
    from lfd.io import mcap
    from lfd_mcap.ros2 import _decoder_factory

    for path in bag.files:
        if sqlite.is_sqlite(path):
            decoded = sqlite.iter_decoded(path, [topic])
        else:
            decoded = mcap.iter_decoded(path, [_decoder_factory()], topics=[topic])
        for _, log_ns, msg in decoded:
            return int(log_ns), msg
    return None


def _info_topic(topic: str, topics: dict[str, str]) -> str | None:
    infos = [t for t, k in topics.items() if msgs.norm(k) == msgs.norm(INFO)]
    sibling = topic.rsplit("/", 1)[0] + "/camera_info"
    return sibling if sibling in infos else (sorted(infos)[0] if infos else None)


def cloud_points_of(bag: Any, topic: str, topics: dict[str, str], tree: Any, base: str, clock: Any) -> np.ndarray:
    """The first cloud (or depth image) of ``topic``, in the base frame ``base``: (N, 3) or (H, W, 3)."""
    where = f"ROS 2 bag {bag.where!r}, source.cloud_topic {topic!r}"
    available = ", ".join(f"{t} ({k})" for t, k in sorted(topics.items())) or "none"
    if topic not in topics:
        raise DataError(
            f"{where}: the bag has no such topic: expected a {' or '.join(CLOUD_TYPES)} topic, received a bag with "
            f"the topics: {available}. Set source.cloud_topic to one of those, or to null."
        )
    kind = msgs.norm(topics[topic])
    if kind not in {msgs.norm(k) for k in CLOUD_TYPES}:
        raise DataError(
            f"{where}: the topic has the type {topics[topic]}: expected {' or '.join(CLOUD_TYPES)}. Point "
            "source.cloud_topic at the camera's points or depth image."
        )
    first = _first(bag, topic)
    if first is None:
        raise DataError(
            f"{where}: the topic has no message: expected at least one {topics[topic]} (the scene at the start of "
            "the demonstration), received 0. Record the camera's topic too, or set source.cloud_topic=null."
        )
    log_ns, msg = first
    if kind == msgs.norm(CLOUD):
        pts = cloud_points(msg, where)
    else:
        info_topic = _info_topic(topic, topics)
        info = _first(bag, info_topic) if info_topic is not None else None
        if info is None:
            raise DataError(
                f"{where}: the depth image has no {INFO} message in the bag: expected one for its intrinsics, "
                "received none. Record the camera's camera_info topic too."
            )
        pts = depth_points(msg, info[1], where)
    frame = str(msg.header.frame_id).lstrip("/")
    if not frame or not base or frame == base.lstrip("/"):
        return pts
    t = np.array([clock.of(log_ns, msg.header)])
    try:
        pose = tree.lookup(base, frame, t, f"{where}: placing the cloud of frame {frame!r} in the base frame: ")[0]
    except DataError as exc:
        raise DataError(
            f"{exc} For the camera: record its pose in /tf_static ({base!r} to {frame!r}, through any frames), or "
            "publish the cloud in the base frame."
        ) from exc
    from scipy.spatial.transform import Rotation

    return pts @ Rotation.from_quat(pose[3:]).as_matrix().T + pose[:3]


def cloud_objects(
    bag: Any, source: Any, topics: dict[str, str], tree: Any, base: str, clock: Any
) -> tuple[ObjectObservation, ...]:
    """The objects the configured perception finds in the bag's first message on ``source.cloud_topic``."""
    topic = source.cloud_topic
    where = f"ROS 2 bag {bag.where!r}, source.cloud_topic {topic!r}"
    stage = build_perception(source.perception, where)
    pts = cloud_points_of(bag, topic, topics, tree, base, clock)
    try:
        found = tuple(stage.perceive(pts))
    except DataError as exc:
        raise DataError(f"{where}: {exc}") from exc
    if not found:
        raise DataError(
            f"{where}: perception found no object in the first cloud: expected the boxes on the table, received "
            "none. Check the camera's view and perception.workspace."
        )
    return found
