"""The camera's view from a ROS 2 bag: ``sensor_msgs/msg/PointCloud2``, or a depth ``Image`` with its ``CameraInfo``.

Read with ``rosbags`` (pure Python; rosbag2 folders in sqlite3 or MCAP storage, and single files), the
``ros`` extra. :func:`read_bag_cloud` returns the points of the first message of ``topic`` (default:
the first PointCloud2 topic, else the first depth image topic), ``(H, W, 3)`` for an organized cloud or
an image, in the message's own frame (a camera's optical frame), decoded by :mod:`lfd.io.ros_cloud` (shared
with the ``mcap`` source's ``source.cloud_topic``).
:func:`bag_transform` gives the camera's pose in the robot's frame from the bag's ``/tf_static`` and
``/tf`` (the first transform of each child frame, chained up to the base frame).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError, StageUnavailableError
from lfd.io.ros_cloud import CLOUD as _CLOUD
from lfd.io.ros_cloud import IMAGE as _IMAGE
from lfd.io.ros_cloud import INFO as _INFO
from lfd.io.ros_cloud import cloud_points, depth_points

__all__ = ["read_bag_cloud", "is_bag", "bag_transform"]


def is_bag(path: Path) -> bool:
    """A rosbag2 folder (its ``metadata.yaml``), or a ``.db3`` / ``.mcap`` file."""
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or path.suffix.lower() in (".db3", ".mcap")


def read_bag_cloud(path: Path, topic: str | None = None) -> tuple[np.ndarray, str]:
    """The points of the bag's first cloud (or depth image) message on ``topic``, and their ``frame_id``."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError as exc:
        raise StageUnavailableError(
            f"scene=cloud reads the ROS 2 bag {path} with rosbags: expected it importable, received ImportError "
            f"({exc}). Install the ROS extra: pip install 'lfd[ros]'."
        ) from None
    try:
        with AnyReader([Path(path)]) as reader:
            kinds = {c.topic: c.msgtype for c in reader.connections}
            chosen = topic or next((t for t, k in kinds.items() if k == _CLOUD), None)
            chosen = chosen or next((t for t, k in kinds.items() if k == _IMAGE), None)
            if chosen not in kinds or kinds[chosen] not in (_CLOUD, _IMAGE):
                raise DataError(
                    f"The bag {path} has no {'topic ' + repr(topic) if topic else 'cloud'} to perceive: expected a "
                    f"{_CLOUD} or a depth {_IMAGE} topic, received {kinds or 'no topics'}. Set scene.topic to one."
                )
            info = None
            if kinds[chosen] == _IMAGE:
                infos = [c for c in reader.connections if c.msgtype == _INFO]
                for conn, _, raw in reader.messages(connections=infos):
                    info = reader.deserialize(raw, conn.msgtype)
                    break
                if info is None:
                    raise DataError(
                        f"The depth image {chosen!r} of {path} has no {_INFO} in the bag: expected one for its "
                        "intrinsics. Record the camera's camera_info topic too."
                    )
            conns = [c for c in reader.connections if c.topic == chosen]
            for conn, _, raw in reader.messages(connections=conns):
                msg: Any = reader.deserialize(raw, conn.msgtype)
                frame = str(msg.header.frame_id)
                return (
                    cloud_points(msg, str(path)) if conn.msgtype == _CLOUD else depth_points(msg, info, str(path))
                ), frame
    except (DataError, StageUnavailableError):
        raise
    except Exception as exc:  # rosbags' own errors: a damaged or unknown bag
        raise DataError(f"The ROS 2 bag {path} cannot be read: {type(exc).__name__}: {exc}.") from None
    raise DataError(f"The topic {chosen!r} of {path} has no message: expected at least one.")


def bag_transform(path: Path, frame: str, base: str) -> np.ndarray:
    """The pose (4, 4) of ``frame`` in ``base`` from the bag's tf messages (``tf2_msgs/msg/TFMessage``)."""
    from rosbags.highlevel import AnyReader
    from scipy.spatial.transform import Rotation

    parents: dict[str, tuple[str, np.ndarray]] = {}
    with AnyReader([Path(path)]) as reader:
        conns = [c for c in reader.connections if c.msgtype == "tf2_msgs/msg/TFMessage"]
        for conn, _, raw in reader.messages(connections=conns):
            msg: Any = reader.deserialize(raw, conn.msgtype)
            for tf in msg.transforms:
                child = str(tf.child_frame_id).lstrip("/")
                if child in parents:
                    continue
                t, q = tf.transform.translation, tf.transform.rotation
                m = np.eye(4)
                m[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
                m[:3, 3] = [t.x, t.y, t.z]
                parents[child] = (str(tf.header.frame_id).lstrip("/"), m)
    pose, at, seen = np.eye(4), frame.lstrip("/"), []
    while at != base.lstrip("/"):
        if at not in parents or at in seen:
            raise DataError(
                f"The bag {path} has no tf chain from {base!r} to the camera's frame {frame!r}: expected /tf_static or "
                f"/tf transforms linking them, received child frames {sorted(parents) or 'none'}. Set scene.base_frame "
                "to the root of its tree, or place the camera with camera.position and camera.target "
                "(scene.frame=camera)."
            )
        seen.append(at)
        parent, m = parents[at]
        pose = m @ pose
        at = parent
    return pose
