"""ROS 2 bags written the way rosbag2 writes them, with ``rosbags`` (bag folders, metadata.yaml, MCAP storage).

A demonstration (an lfd :class:`~lfd.types.Recording`) becomes the messages a real cell
publishes: the left end effector as ``geometry_msgs/PoseStamped`` in ``world``, the right
one only on ``/tf`` (``world -> torso -> right_base`` static, ``right_base -> right_tool``
moving), the left vacuum as ``std_msgs/Bool``, the right finger as a
``sensor_msgs/JointState`` width, and the objects as one ``vision_msgs/Detection3DArray``.
:func:`write_bag` writes them as one bag folder, split into several files when asked
(``<name>_0.mcap``, ``<name>_1.mcap``, ... with the metadata.yaml listing them).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from lfd import quaternion as quat
from lfd.types import Recording

T0_NS = 1_700_000_000_000_000_000
FINGER_OPEN, FINGER_CLOSED = 0.08, 0.0
#: the static frames of the right arm: world -> torso -> right_base
TORSO = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0])
RIGHT_BASE = np.array([0.1, -0.2, 0.3, *quat.from_axis_angle([0, 0, 1], 0.4)])

GRIPPER_COMMAND = "float64 position\nfloat64 max_effort\n"
OBJECT_HYPOTHESIS = "string class_id\nfloat64 score\n"
HYPOTHESIS_WITH_POSE = "vision_msgs/ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n"
BOUNDING_BOX = "geometry_msgs/Pose center\ngeometry_msgs/Vector3 size\n"
DETECTION = (
    "std_msgs/Header header\n"
    "vision_msgs/ObjectHypothesisWithPose[] results\n"
    "vision_msgs/BoundingBox3D bbox\n"
    "string id\n"
)
DETECTIONS = "std_msgs/Header header\nvision_msgs/Detection3D[] detections\n"


def typestore() -> Any:
    """ROS 2 Humble's types, plus vision_msgs and control_msgs' GripperCommand from their definitions."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    extra: dict = {}
    for name, text in [
        ("control_msgs/msg/GripperCommand", GRIPPER_COMMAND),
        ("vision_msgs/msg/ObjectHypothesis", OBJECT_HYPOTHESIS),
        ("vision_msgs/msg/ObjectHypothesisWithPose", HYPOTHESIS_WITH_POSE),
        ("vision_msgs/msg/BoundingBox3D", BOUNDING_BOX),
        ("vision_msgs/msg/Detection3D", DETECTION),
        ("vision_msgs/msg/Detection3DArray", DETECTIONS),
    ]:
        extra.update(get_types_from_msg(text, name))
    store.register(extra)
    return store


class Messages:
    """Builders of the messages, from one typestore."""

    def __init__(self) -> None:
        self.store = typestore()
        self.T = self.store.types

    def header(self, ns: int, frame: str) -> Any:
        return self.T["std_msgs/msg/Header"](
            stamp=self.T["builtin_interfaces/msg/Time"](sec=int(ns) // 10**9, nanosec=int(ns) % 10**9), frame_id=frame
        )

    def pose(self, p: np.ndarray) -> Any:
        T = self.T
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2])),
            orientation=T["geometry_msgs/msg/Quaternion"](x=float(p[3]), y=float(p[4]), z=float(p[5]), w=float(p[6])),
        )

    def transform(self, ns: int, parent: str, child: str, p: np.ndarray) -> Any:
        T = self.T
        return T["geometry_msgs/msg/TransformStamped"](
            header=self.header(ns, parent),
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(p[0]), y=float(p[1]), z=float(p[2])),
                rotation=T["geometry_msgs/msg/Quaternion"](x=float(p[3]), y=float(p[4]), z=float(p[5]), w=float(p[6])),
            ),
        )

    def tf(self, *transforms: Any) -> Any:
        return self.T["tf2_msgs/msg/TFMessage"](transforms=list(transforms))

    def pose_stamped(self, ns: int, frame: str, p: np.ndarray) -> Any:
        return self.T["geometry_msgs/msg/PoseStamped"](header=self.header(ns, frame), pose=self.pose(p))

    def pose_with_covariance(self, ns: int, frame: str, p: np.ndarray) -> Any:
        T = self.T
        inner = T["geometry_msgs/msg/PoseWithCovariance"](pose=self.pose(p), covariance=np.zeros(36))
        return T["geometry_msgs/msg/PoseWithCovarianceStamped"](header=self.header(ns, frame), pose=inner)

    def bool(self, value: bool) -> Any:
        return self.T["std_msgs/msg/Bool"](data=bool(value))

    def joint_state(self, ns: int, names: list[str], positions: list[float]) -> Any:
        return self.T["sensor_msgs/msg/JointState"](
            header=self.header(ns, ""),
            name=names,
            position=np.asarray(positions, float),
            velocity=np.zeros(0),
            effort=np.zeros(0),
        )

    def gripper_command(self, position: float) -> Any:
        return self.T["control_msgs/msg/GripperCommand"](position=float(position), max_effort=10.0)

    def detections(self, ns: int, frame: str, objects: Any) -> Any:
        T = self.T
        dets = []
        for o in objects:
            hyp = T["vision_msgs/msg/ObjectHypothesisWithPose"](
                hypothesis=T["vision_msgs/msg/ObjectHypothesis"](class_id="box", score=1.0),
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=self.pose(o.pose), covariance=np.zeros(36)),
            )
            box = T["vision_msgs/msg/BoundingBox3D"](
                center=self.pose(o.pose),
                size=T["geometry_msgs/msg/Vector3"](x=float(o.size[0]), y=float(o.size[1]), z=float(o.size[2])),
            )
            dets.append(
                T["vision_msgs/msg/Detection3D"](header=self.header(ns, frame), results=[hyp], bbox=box, id=o.name)
            )
        return T["vision_msgs/msg/Detection3DArray"](header=self.header(ns, frame), detections=dets)


def demonstration(rec: Recording, m: Messages, offset_ns: int = T0_NS) -> list[tuple[str, str, int, Any]]:
    """The messages ``(topic, type, log ns, message)`` a cell publishes during ``rec`` (see the module docstring)."""
    out: list[tuple[str, str, int, Any]] = []
    left, right = rec.arms["left"], rec.arms["right"]
    ns = offset_ns + np.round(left.t * 1e9).astype(np.int64)
    world_to_base = _compose(TORSO, RIGHT_BASE)
    statics = m.tf(m.transform(ns[0], "world", "torso", TORSO), m.transform(ns[0], "torso", "right_base", RIGHT_BASE))
    out.append(("/tf_static", "tf2_msgs/msg/TFMessage", int(ns[0]), statics))
    out.append(("/objects", "vision_msgs/msg/Detection3DArray", int(ns[0]), m.detections(ns[0], "world", rec.objects)))
    names = ["right_finger", "right_wrist"]
    for k, t_ns in enumerate(ns):
        t_ns = int(t_ns)
        out.append(
            ("/left/ee_pose", "geometry_msgs/msg/PoseStamped", t_ns, m.pose_stamped(t_ns, "world", left.pose[k]))
        )
        tool = _compose(_invert(world_to_base), right.pose[k])  # the right tool in its own base
        out.append(("/tf", "tf2_msgs/msg/TFMessage", t_ns, m.tf(m.transform(t_ns, "right_base", "right_tool", tool))))
        if k == 0 or left.gripper[k] != left.gripper[k - 1]:
            out.append(("/left/gripper", "std_msgs/msg/Bool", t_ns, m.bool(left.gripper[k])))
        width = FINGER_CLOSED if right.gripper[k] else FINGER_OPEN
        out.append(("/joint_states", "sensor_msgs/msg/JointState", t_ns, m.joint_state(t_ns, names, [width, 0.1 * k])))
    return out


#: how :func:`demonstration`'s bags are read (source.* keys)
DEMO_SOURCE: dict[str, Any] = {
    "base_frame": "world",
    "left": {"pose_topic": "/left/ee_pose", "gripper_topic": "/left/gripper"},
    "right": {
        "pose_topic": "/tf",
        "parent_frame": "world",
        "child_frame": "right_tool",
        "gripper_topic": "/joint_states",
        "gripper_joint": "right_finger",
        "gripper_threshold": 0.01,
    },
    "objects_topic": "/objects",
}


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.concatenate([a[:3] + quat.rotate(a[3:], b[..., :3]), quat.multiply(a[3:], b[..., 3:])], axis=-1)


def _invert(a: np.ndarray) -> np.ndarray:
    q = quat.conjugate(a[3:])
    return np.concatenate([-quat.rotate(q, a[:3]), q])


def write_bag(
    folder: Path, messages: list[tuple[str, str, int, Any]], m: Messages, parts: int = 1, storage: str = "mcap"
) -> Path:
    """A bag folder ``folder`` (named by it) of ``messages``, in ``parts`` files as rosbag2 splits them.

    ``storage``: ``"mcap"`` (rosbag2's default from Jazzy) or ``"sqlite3"`` (``.db3``, the default before).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin, ext = (StoragePlugin.MCAP, "mcap") if storage == "mcap" else (StoragePlugin.SQLITE3, "db3")

    messages = sorted(messages, key=lambda x: x[2])
    chunks = np.array_split(np.arange(len(messages)), parts)
    folder.mkdir(parents=True, exist_ok=True)
    metas = []
    for k, idx in enumerate(chunks):
        part = folder.parent / f".{folder.name}_{k}"
        with Writer(part, version=9, storage_plugin=plugin) as w:
            conns: dict[str, Any] = {}
            for i in idx:
                topic, type_, ns, msg = messages[i]
                if topic not in conns:
                    conns[topic] = w.add_connection(topic, type_, typestore=m.store)
                w.write(conns[topic], ns, m.store.serialize_cdr(msg, type_))
        name = f"{folder.name}_{k}.{ext}" if parts > 1 else f"{folder.name}.{ext}"
        shutil.move(str(part / f"{part.name}.{ext}"), folder / name)
        meta = yaml.safe_load((part / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        meta["relative_file_paths"] = [name]
        meta["files"][0]["path"] = name
        metas.append(meta)
        shutil.rmtree(part)
    merged = metas[0]
    merged["relative_file_paths"] = [p for meta in metas for p in meta["relative_file_paths"]]
    merged["files"] = [f for meta in metas for f in meta["files"]]
    merged["message_count"] = sum(meta["message_count"] for meta in metas)
    (folder / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": merged}))
    return folder
