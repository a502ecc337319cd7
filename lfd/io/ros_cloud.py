"""Points from ROS 2 camera messages: ``sensor_msgs/msg/PointCloud2``, or a depth ``Image`` with its ``CameraInfo``.

Shared by every reader of camera messages in bags (``scene=cloud``'s, and the ``mcap`` source's
``source.cloud_topic``), whatever decoded the message (``rosbags`` or ``mcap-ros2-support``): the
functions read its fields only. Points are in the message's own frame (a camera's optical frame),
``(H, W, 3)`` for an organized cloud or an image, ``(N, 3)`` otherwise, float64. A depth image is
back-projected with its CameraInfo's ``k`` (``16UC1``: millimetres, ``32FC1``: metres; 0 and NaN: no depth).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.errors import DataError

__all__ = ["CLOUD", "IMAGE", "INFO", "cloud_points", "depth_points", "message_bytes"]

CLOUD = "sensor_msgs/msg/PointCloud2"
IMAGE = "sensor_msgs/msg/Image"
INFO = "sensor_msgs/msg/CameraInfo"
_POINT_FIELD = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def message_bytes(data: Any) -> bytes:
    """A ``uint8[]`` field as bytes (rosbags gives a numpy array, mcap-ros2-support bytes or a list)."""
    if isinstance(data, bytes | bytearray | memoryview):
        return bytes(data)
    return np.asarray(data, dtype=np.uint8).tobytes()


def cloud_points(msg: Any, where: str) -> np.ndarray:
    """The x, y, z of a PointCloud2 message; ``where`` (e.g. the bag and topic) starts the error messages."""
    names = [str(f.name) for f in msg.fields]
    if not {"x", "y", "z"} <= set(names):
        raise DataError(f"The PointCloud2 of {where} has the fields {names}: expected x, y and z.")
    order = ">" if msg.is_bigendian else "<"
    fields = {str(f.name): f for f in msg.fields if str(f.name) in ("x", "y", "z")}
    kinds = {k: int(fields[k].datatype) for k in "xyz"}
    if any(v not in _POINT_FIELD for v in kinds.values()):
        raise DataError(f"The PointCloud2 of {where} has x, y, z of datatypes {kinds}: expected PointField 1-8.")
    dtype = np.dtype(
        {
            "names": list("xyz"),
            "formats": [order + _POINT_FIELD[kinds[k]] for k in "xyz"],
            "offsets": [int(fields[k].offset) for k in "xyz"],
            "itemsize": int(msg.point_step),
        }
    )
    width, height, step, row_step = int(msg.width), int(msg.height), int(msg.point_step), int(msg.row_step)
    n = width * height
    data = message_bytes(msg.data)
    body = b"".join(data[r * row_step : r * row_step + width * step] for r in range(height))
    if len(body) < n * step:
        raise DataError(
            f"The PointCloud2 of {where} is cut short: expected {n * step} bytes of points, received {len(body)}."
        )
    rec = np.frombuffer(body, dtype=dtype, count=n)
    xyz = np.stack([rec[k].astype(np.float64) for k in "xyz"], axis=1)
    return xyz.reshape(height, width, 3) if height > 1 else xyz


def depth_points(msg: Any, info: Any, where: str) -> np.ndarray:
    """The depth image ``msg`` back-projected (H, W, 3) with the intrinsics ``k`` of ``info`` (a CameraInfo)."""
    enc = str(msg.encoding).upper()
    kinds = {"16UC1": ("u2", 0.001), "MONO16": ("u2", 0.001), "32FC1": ("f4", 1.0)}
    if enc not in kinds:
        raise DataError(f"The depth image of {where} is {msg.encoding!r}: expected 16UC1 (mm) or 32FC1 (m).")
    kind, scale = kinds[enc]
    order = ">" if msg.is_bigendian else "<"
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = message_bytes(msg.data)
    size = np.dtype(kind).itemsize
    body = b"".join(data[r * step : r * step + w * size] for r in range(h))
    if len(body) < h * w * size:
        raise DataError(
            f"The depth image of {where} is cut short: expected {h * w * size} bytes, received {len(body)}."
        )
    depth = np.frombuffer(body, dtype=order + kind).reshape(h, w).astype(np.float64) * scale
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    k = np.asarray(info.k, dtype=np.float64).reshape(3, 3)
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    return np.stack([(u - k[0, 2]) * depth / k[0, 0], (v - k[1, 2]) * depth / k[1, 1], depth], axis=-1)
