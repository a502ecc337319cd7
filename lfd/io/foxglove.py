"""Foxglove's schemas and message builders: JSON messages that Foxglove draws with no extension.

lfd writes MCAP files with ``json`` message encoding and ``jsonschema`` schema
encoding, under Foxglove's schemas (:data:`FOXGLOVE_SCHEMAS`: ``foxglove.PoseInFrame``,
``foxglove.PosesInFrame``, ``foxglove.SceneUpdate``, ``foxglove.FrameTransform``,
``foxglove.FrameTransforms``, ``foxglove.Log``, ``foxglove.PointCloud``). Their JSON Schemas are Foxglove's own,
as published (``@foxglove/schemas`` 2.1.0, MIT), shipped unchanged in
``lfd/io/foxglove_schemas/`` and embedded as they are in every file lfd writes; every
message the builders below make validates against them (every field Foxglove requires
is written, empty lists included; times are ``{sec, nsec}``). lfd's own channels use
``lfd.*`` schema names with a permissive object schema.
Times are seconds here; :func:`to_ns` gives MCAP's integer nanoseconds (negative
times are clipped to 0, since MCAP times are unsigned).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from importlib.resources import files
from typing import Any, TypeAlias

import numpy as np

__all__ = [
    *(
        "SCHEMAS",
        "FOXGLOVE_SCHEMAS",
        "LOG_LEVELS",
        "FRAME",
        "schema_bytes",
        "to_ns",
        "stamp",
        "pose_msg",
        "pose_array",
        "pose_in_frame",
    ),
    *("poses_in_frame", "frame_transform", "frame_transforms", "color", "shape", "line_strip", "text", "entity"),
    *("scene_update", "log_msg", "poses_in_frame_json", "point_cloud"),
]

_Vector: TypeAlias = Sequence[float] | np.ndarray  # a pose (7,) or a size (3,): list, tuple or array

# ---------------------------------------------------------------- JSON Schemas
#: the Foxglove schemas lfd writes, Foxglove's own JSON Schemas as published (lfd/io/foxglove_schemas/)
FOXGLOVE_SCHEMAS = (
    "foxglove.PoseInFrame",
    "foxglove.PosesInFrame",
    "foxglove.SceneUpdate",
    "foxglove.FrameTransform",
    "foxglove.FrameTransforms",
    "foxglove.Log",
    "foxglove.PointCloud",
)


def _published(name: str) -> dict[str, Any]:
    return json.loads((files("lfd.io") / "foxglove_schemas" / f"{name}.json").read_text(encoding="utf-8"))


SCHEMAS: dict[str, dict[str, Any]] = {
    **{name: _published(name) for name in FOXGLOVE_SCHEMAS},
    # /robot_description: the URDF, as ROS publishes it (Foxglove's URDF layer reads this topic)
    "std_msgs/String": {
        "title": "std_msgs/String",
        "type": "object",
        "properties": {"data": {"type": "string"}},
        "required": ["data"],
    },
}
LOG_LEVELS = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}
FRAME = "world"


def schema_bytes(name: str) -> bytes:
    """The JSON Schema of ``name``; ``lfd.*`` names get a permissive object schema."""
    schema = SCHEMAS.get(name, {"title": name, "type": ["object", "array"]})
    return json.dumps(schema, separators=(",", ":")).encode()


# ------------------------------------------------------------- message builders
def to_ns(t: float) -> int:
    """Seconds to MCAP log time in integer nanoseconds (clipped at 0)."""
    return max(0, int(round(float(t) * 1e9)))


def stamp(t: float) -> dict[str, int]:
    """Foxglove ``time`` ``{sec, nsec}`` from seconds."""
    sec, nsec = divmod(to_ns(t), 1_000_000_000)
    return {"sec": int(sec), "nsec": int(nsec)}


def pose_msg(pose: _Vector) -> dict[str, Any]:
    """Foxglove ``Pose`` from lfd's ``(x, y, z, qx, qy, qz, qw)``."""
    x, y, z, qx, qy, qz, qw = map(float, pose.tolist() if isinstance(pose, np.ndarray) else pose)
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def pose_array(msg: dict[str, Any]) -> np.ndarray:
    """lfd's ``(7,)`` pose from a Foxglove ``Pose`` message."""
    p, q = msg["position"], msg["orientation"]
    return np.array([p["x"], p["y"], p["z"], q["x"], q["y"], q["z"], q["w"]], dtype=np.float64)


def pose_in_frame(t: float, pose: _Vector, frame: str = FRAME) -> dict[str, Any]:
    return {"timestamp": stamp(t), "frame_id": frame, "pose": pose_msg(pose)}


_POSE = '{"position":{"x":%r,"y":%r,"z":%r},"orientation":{"x":%r,"y":%r,"z":%r,"w":%r}}'
_POSE_IN_FRAME = '{"timestamp":{"sec":%d,"nsec":%d},"frame_id":%s,"pose":' + _POSE + "}"


def poses_in_frame_json(
    times: Sequence[float], poses: np.ndarray, frame: str = FRAME, origin_ns: int = 0
) -> list[bytes]:
    """JSON ``PoseInFrame`` messages (m,) for ``poses`` (m, 7): ``json.dumps(pose_in_frame(t, pose))``'s bytes
    (floats by their ``repr``), by one template: the dicts and the encoder took most of a run log's time."""
    poses = np.asarray(poses, dtype=np.float64)
    if not np.isfinite(poses).all():
        raise ValueError("Out of range float values are not JSON compliant")
    name = json.dumps(frame)
    return [
        (_POSE_IN_FRAME % (*divmod(origin_ns + to_ns(t), 1_000_000_000), name, *p)).encode()
        for t, p in zip(times, poses.tolist())
    ]


def poses_in_frame_encoded(t: float, poses: np.ndarray, frame: str = FRAME, origin_ns: int = 0) -> bytes:
    """``json.dumps(poses_in_frame(t, poses, frame))``'s bytes, its stamp shifted by ``origin_ns``, poses (n, 7).

    The same template as :func:`poses_in_frame_json`: a whole path as dicts, walked by the stamp
    shift and the encoder, was most of the run log's time at the paper's size."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 7)
    if not np.isfinite(poses).all():
        raise ValueError("Out of range float values are not JSON compliant")
    sec, nsec = divmod(origin_ns + to_ns(t), 1_000_000_000)
    body = ",".join([_POSE % tuple(p) for p in poses.tolist()])
    return f'{{"timestamp":{{"sec":{sec},"nsec":{nsec}}},"frame_id":{json.dumps(frame)},"poses":[{body}]}}'.encode()


def poses_in_frame(t: float, poses: np.ndarray, frame: str = FRAME) -> dict[str, Any]:
    """One ``PosesInFrame`` holding a whole path, poses of shape (n, 7)."""
    return {"timestamp": stamp(t), "frame_id": frame, "poses": [pose_msg(p) for p in np.asarray(poses, float).tolist()]}


def frame_transforms(t: float, transforms: dict[str, tuple[str, _Vector]]) -> dict[str, Any]:
    """Foxglove ``FrameTransforms``: ``{child: (parent, pose of child in parent)}`` at one time."""
    return {"transforms": [frame_transform(t, pose, child, parent) for child, (parent, pose) in transforms.items()]}


def frame_transform(t: float, pose: _Vector, child: str, parent: str = FRAME) -> dict[str, Any]:
    """Foxglove ``FrameTransform`` placing frame ``child`` at ``pose`` in ``parent``."""
    msg = pose_msg(pose)
    return {
        "timestamp": stamp(t),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": msg["position"],
        "rotation": msg["orientation"],
    }


def color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def shape(pose: _Vector, size: _Vector, rgba: dict[str, float]) -> dict[str, Any]:
    """A cube or sphere primitive (same fields in Foxglove)."""
    return {"pose": pose_msg(pose), "size": dict(zip("xyz", (float(s) for s in size))), "color": rgba}


def line_strip(points: np.ndarray, rgba: dict[str, float], thickness: float = 0.005) -> dict[str, Any]:
    """A line through ``points`` (n, 3), in world coordinates."""
    pts = [{"x": x, "y": y, "z": z} for x, y, z in np.asarray(points, float)[:, :3].tolist()]
    return {
        "type": 0,
        "pose": pose_msg((0, 0, 0, 0, 0, 0, 1)),
        "thickness": thickness,
        "scale_invariant": False,
        "points": pts,
        "color": rgba,
        "colors": [],
        "indices": [],
    }


def text(pose: _Vector, label: str, rgba: dict[str, float], font_size: float = 0.03) -> dict[str, Any]:
    return {
        "pose": pose_msg(pose),
        "billboard": True,
        "font_size": font_size,
        "scale_invariant": False,
        "color": rgba,
        "text": label,
    }


_PRIMITIVES = ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")


def entity(
    t: float,
    entity_id: str,
    frame: str = FRAME,
    metadata: dict[str, str] | None = None,
    **primitives: list[dict[str, Any]],
) -> dict[str, Any]:
    """A ``SceneEntity`` with primitives by kind: ``cubes=[...]``, ``spheres=[...]``, ``lines=[...]``;
    ``metadata`` as Foxglove's key-value pairs."""
    ent: dict[str, Any] = {
        "timestamp": stamp(t),
        "frame_id": frame,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": str(k), "value": str(v)} for k, v in (metadata or {}).items()],
    }
    for kind in _PRIMITIVES:  # Foxglove's schema requires every list, empty or not
        ent[kind] = list(primitives.get(kind, ()))
    return ent


def scene_update(entities: Sequence[dict[str, Any]]) -> dict[str, Any]:
    return {"deletions": [], "entities": list(entities)}


def point_cloud(t: float, points: np.ndarray, frame: str = FRAME) -> dict[str, Any]:
    """A ``foxglove.PointCloud`` of ``points`` (N, 3): x, y, z as little-endian float32, base64 in JSON."""
    import base64

    xyz = np.asarray(points, dtype="<f4").reshape(-1, 3)
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    fields = [{"name": name, "offset": 4 * k, "type": 7} for k, name in enumerate("xyz")]  # 7: FLOAT32
    return {
        "timestamp": stamp(t),
        "frame_id": frame,
        "pose": pose_msg([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        "point_stride": 12,
        "fields": fields,
        "data": base64.b64encode(np.ascontiguousarray(xyz).tobytes()).decode("ascii"),
    }


def log_msg(t: float, level: str, message: str, name: str = "lfd") -> dict[str, Any]:
    return {"timestamp": stamp(t), "level": LOG_LEVELS[level], "message": message, "name": name, "file": "", "line": 0}
