"""The one place that knows MCAP and Foxglove: JSON messages with Foxglove schema names.

lfd writes MCAP files with ``json`` message encoding and ``jsonschema`` schema
encoding, under Foxglove's schema NAMES and field layouts (``foxglove.PoseInFrame``,
``foxglove.PosesInFrame``, ``foxglove.SceneUpdate``, ``foxglove.FrameTransform``,
``foxglove.Log``), so that Foxglove draws the arms' paths and the objects with no
extension. The JSON Schemas below are faithful minimal versions of Foxglove's
(same names, same fields; optional fields lfd never writes are left out).
lfd's own channels use ``lfd.*`` schema names with a permissive object schema.

Times: MCAP log times are integer nanoseconds; lfd converts seconds with
:func:`to_ns` (negative times are clipped to 0, since MCAP times are unsigned).
Exact arrays travel as ``.npy`` attachments (:func:`npy_bytes`, never pickled).
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from lfd.errors import DataError

# ---------------------------------------------------------------- JSON Schemas
_NUM, _STR, _BOOL, _INT = {"type": "number"}, {"type": "string"}, {"type": "boolean"}, {"type": "integer"}


def _obj(title: str, **props: Any) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": props, "required": list(props)}


def _arr(item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": item}


_TIME = {"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0},
         "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}
_VEC3 = _obj("foxglove.Vector3", x=_NUM, y=_NUM, z=_NUM)
_POINT3 = _obj("foxglove.Point3", x=_NUM, y=_NUM, z=_NUM)
_QUAT = _obj("foxglove.Quaternion", x=_NUM, y=_NUM, z=_NUM, w=_NUM)
_POSE = _obj("foxglove.Pose", position=_VEC3, orientation=_QUAT)
_COLOR = _obj("foxglove.Color", r=_NUM, g=_NUM, b=_NUM, a=_NUM)
_SHAPE = dict(pose=_POSE, size=_VEC3, color=_COLOR)
_ENTITY = {
    "title": "foxglove.SceneEntity", "type": "object",
    "properties": {
        "timestamp": _TIME, "frame_id": _STR, "id": _STR,
        "lifetime": {"type": "object", "title": "duration", "properties": {"sec": _INT, "nsec": _INT}},
        "frame_locked": _BOOL,
        "metadata": _arr(_obj("foxglove.KeyValuePair", key=_STR, value=_STR)),
        "cubes": _arr(_obj("foxglove.CubePrimitive", **_SHAPE)),
        "spheres": _arr(_obj("foxglove.SpherePrimitive", **_SHAPE)),
        "arrows": _arr(_obj("foxglove.ArrowPrimitive", pose=_POSE, shaft_length=_NUM, shaft_diameter=_NUM,
                            head_length=_NUM, head_diameter=_NUM, color=_COLOR)),
        "lines": _arr(_obj("foxglove.LinePrimitive", type={"type": "integer", "description": "0 LINE_STRIP, "
                           "1 LINE_LOOP, 2 LINE_LIST"}, pose=_POSE, thickness=_NUM, scale_invariant=_BOOL,
                           points=_arr(_POINT3), color=_COLOR, colors=_arr(_COLOR), indices=_arr(_INT))),
        "texts": _arr(_obj("foxglove.TextPrimitive", pose=_POSE, billboard=_BOOL, font_size=_NUM,
                           scale_invariant=_BOOL, color=_COLOR, text=_STR)),
    },
}
SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.PoseInFrame": _obj("foxglove.PoseInFrame", timestamp=_TIME, frame_id=_STR, pose=_POSE),
    "foxglove.PosesInFrame": _obj("foxglove.PosesInFrame", timestamp=_TIME, frame_id=_STR, poses=_arr(_POSE)),
    "foxglove.SceneUpdate": {"title": "foxglove.SceneUpdate", "type": "object", "properties": {
        "deletions": _arr({"type": "object", "title": "foxglove.SceneEntityDeletion"}), "entities": _arr(_ENTITY)}},
    "foxglove.FrameTransform": _obj("foxglove.FrameTransform", timestamp=_TIME, parent_frame_id=_STR,
                                    child_frame_id=_STR, translation=_VEC3, rotation=_QUAT),
    "foxglove.Log": _obj("foxglove.Log", timestamp=_TIME, level={"type": "integer", "description":
                         "0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL"},
                         message=_STR, name=_STR, file=_STR, line={"type": "integer", "minimum": 0}),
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


def pose_msg(pose: Sequence[float]) -> dict[str, Any]:
    """Foxglove ``Pose`` from lfd's ``(x, y, z, qx, qy, qz, qw)``."""
    x, y, z, qx, qy, qz, qw = map(float, pose.tolist() if isinstance(pose, np.ndarray) else pose)
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def pose_array(msg: dict[str, Any]) -> np.ndarray:
    """lfd's ``(7,)`` pose from a Foxglove ``Pose`` message."""
    p, q = msg["position"], msg["orientation"]
    return np.array([p["x"], p["y"], p["z"], q["x"], q["y"], q["z"], q["w"]], dtype=np.float64)


def pose_in_frame(t: float, pose: Sequence[float], frame: str = FRAME) -> dict[str, Any]:
    return {"timestamp": stamp(t), "frame_id": frame, "pose": pose_msg(pose)}


def poses_in_frame(t: float, poses: np.ndarray, frame: str = FRAME) -> dict[str, Any]:
    """One ``PosesInFrame`` holding a whole path, poses of shape (n, 7)."""
    return {"timestamp": stamp(t), "frame_id": frame, "poses": [pose_msg(p) for p in np.asarray(poses, float).tolist()]}


def frame_transform(t: float, pose: Sequence[float], child: str, parent: str = FRAME) -> dict[str, Any]:
    """Foxglove ``FrameTransform`` placing frame ``child`` at ``pose`` in ``parent``."""
    msg = pose_msg(pose)
    return {"timestamp": stamp(t), "parent_frame_id": parent, "child_frame_id": child,
            "translation": msg["position"], "rotation": msg["orientation"]}


def color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def shape(pose: Sequence[float], size: Sequence[float], rgba: dict[str, float]) -> dict[str, Any]:
    """A cube or sphere primitive (same fields in Foxglove)."""
    return {"pose": pose_msg(pose), "size": dict(zip("xyz", (float(s) for s in size))), "color": rgba}


def line_strip(points: np.ndarray, rgba: dict[str, float], thickness: float = 0.005) -> dict[str, Any]:
    """A line through ``points`` (n, 3), in world coordinates."""
    pts = [{"x": x, "y": y, "z": z} for x, y, z in np.asarray(points, float)[:, :3].tolist()]
    return {"type": 0, "pose": pose_msg((0, 0, 0, 0, 0, 0, 1)), "thickness": thickness, "scale_invariant": False,
            "points": pts, "color": rgba, "colors": [], "indices": []}


def text(pose: Sequence[float], label: str, rgba: dict[str, float], font_size: float = 0.03) -> dict[str, Any]:
    return {"pose": pose_msg(pose), "billboard": True, "font_size": font_size, "scale_invariant": False,
            "color": rgba, "text": label}


def entity(t: float, entity_id: str, frame: str = FRAME, **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    """A ``SceneEntity`` with primitives by kind: ``cubes=[...]``, ``spheres=[...]``, ``lines=[...]``."""
    ent: dict[str, Any] = {"timestamp": stamp(t), "frame_id": frame, "id": entity_id,
                           "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, "metadata": []}
    for kind in ("arrows", "cubes", "spheres", "lines", "texts"):
        ent[kind] = list(primitives.get(kind, ()))
    return ent


def scene_update(entities: Sequence[dict[str, Any]]) -> dict[str, Any]:
    return {"deletions": [], "entities": list(entities)}


def log_msg(t: float, level: str, message: str, name: str = "lfd") -> dict[str, Any]:
    return {"timestamp": stamp(t), "level": LOG_LEVELS[level], "message": message, "name": name, "file": "",
            "line": 0}


def jsonable(value: Any) -> Any:
    """Plain JSON data for a message: arrays to lists, NaN/inf to None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            return value.tolist()  # already plain JSON numbers, no need to walk them
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    return repr(value)


# ------------------------------------------------------------------ npy bytes
def npy_bytes(array: np.ndarray) -> bytes:
    """``.npy`` bytes of ``array`` (exact dtype and values, no pickle)."""
    buf = io.BytesIO()
    np.save(buf, np.asarray(array), allow_pickle=False)
    return buf.getvalue()


def npy_array(data: bytes) -> np.ndarray:
    """Inverse of :func:`npy_bytes`; refuses pickled object arrays."""
    return np.load(io.BytesIO(data), allow_pickle=False)


# -------------------------------------------------------------------- writing
class JsonMcapWriter:
    """Writes JSON messages to an MCAP stream; schemas and channels are registered on first use.

    Parameters
    ----------
    stream : binary file object
        Opened by the caller (the caller decides about exclusive create, temp files).
    """

    def __init__(self, stream: IO[bytes]) -> None:
        from mcap.writer import CompressionType, Writer

        from lfd import __version__

        self._writer = Writer(stream, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"lfd {__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._finished = False

    def channel(self, topic: str, schema: str) -> int:
        """The channel id of ``topic`` (registered with ``schema`` the first time)."""
        if topic not in self._channels:
            if schema not in self._schemas:
                self._schemas[schema] = self._writer.register_schema(schema, "jsonschema", schema_bytes(schema))
            self._channels[topic] = self._writer.register_channel(topic, "json", self._schemas[schema])
        return self._channels[topic]

    def write(self, topic: str, schema: str, t: float, message: Any) -> None:
        """Write ``message`` (JSON data) on ``topic`` at log time ``t`` seconds."""
        data = json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
        ns = to_ns(t)
        self._writer.add_message(self.channel(topic, schema), log_time=ns, data=data, publish_time=ns)

    def attach(self, name: str, data: bytes, media_type: str = "application/octet-stream") -> None:
        self._writer.add_attachment(create_time=0, log_time=0, name=name, media_type=media_type, data=data)

    def metadata(self, name: str, values: dict[str, str]) -> None:
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})

    def finish(self) -> None:
        if not self._finished:
            self._writer.finish()
            self._finished = True


# -------------------------------------------------------------------- reading
@dataclass
class McapContents:
    """What could be read from an MCAP file (all of it, or up to the damage)."""

    profile: str = ""
    schemas: dict[str, str] = field(default_factory=dict)  # schema name -> encoding
    topics: dict[str, str] = field(default_factory=dict)  # topic -> schema name
    counts: dict[str, int] = field(default_factory=dict)  # topic -> messages
    attachments: dict[str, bytes] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    complete: bool = True
    problem: str = ""

    @property
    def is_ros2(self) -> bool:
        """A ROS 2 bag: the ros2 profile or ROS 2 message definitions."""
        return self.profile == "ros2" or any(e.startswith("ros2") for e in self.schemas.values())

    def describe(self) -> str:
        """One line of what was readable, for error messages."""
        parts = [f"{n} message(s) on {t!r}" for t, n in self.counts.items()]
        parts += [f"attachment {a!r}" for a in self.attachments]
        return ", ".join(parts) if parts else "nothing past the header"


def scan(path: Path) -> McapContents:
    """Read every record of ``path`` in file order, stopping at the first damaged one.

    Never raises for damaged files: ``complete`` is False and ``problem`` says why
    (mcap's stream reader only stops at the footer, so a truncated file always raises).
    """
    from mcap import records
    from mcap.stream_reader import StreamReader

    out = McapContents()
    schemas: dict[int, records.Schema] = {}
    channels: dict[int, records.Channel] = {}
    try:
        with open(path, "rb") as f:
            for rec in StreamReader(f, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(rec, records.Header):
                    out.profile = rec.profile
                elif isinstance(rec, records.Schema):
                    schemas[rec.id] = rec
                    out.schemas[rec.name] = rec.encoding
                elif isinstance(rec, records.Channel):
                    channels[rec.id] = rec
                    sch = schemas.get(rec.schema_id)
                    out.topics[rec.topic] = sch.name if sch else ""
                elif isinstance(rec, records.Message) and rec.channel_id in channels:
                    topic = channels[rec.channel_id].topic
                    out.counts[topic] = out.counts.get(topic, 0) + 1
                elif isinstance(rec, records.Attachment):
                    out.attachments[rec.name] = rec.data
                elif isinstance(rec, records.Metadata):
                    out.metadata[rec.name] = dict(rec.metadata)
    except Exception as exc:  # mcap raises several types for damage (McapError, struct.error, EOF...)
        out.complete, out.problem = False, f"{type(exc).__name__}: {exc}"
    return out


def iter_json(path: Path, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, decoded JSON)`` of the JSON channels of ``path``, in log-time order."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=topics):
            if channel.message_encoding == "json":
                yield channel.topic, message.log_time, json.loads(message.data)


def iter_decoded(path: Path, decoder_factories: Sequence[Any], topics: Sequence[str] | None = None,
                 ) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log_time_ns, decoded message)`` using the given mcap decoder factories (ROS 2 bags)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=decoder_factories)
        for _schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics):
            yield channel.topic, message.log_time, decoded


def check_readable(path: Path) -> McapContents:
    """The contents of ``path``; :class:`DataError` naming the file when it is damaged or not MCAP."""
    contents = scan(path)
    if not contents.complete:
        raise DataError(
            f"MCAP file {str(path)!r} is truncated or corrupt: expected a complete MCAP file, received one "
            f"that breaks off ({contents.problem}). Could be read: {contents.describe()}. Could not be read: "
            "everything after that point, including the summary and index. Re-record or re-copy the file, "
            "or remove it from the folder."
        )
    return contents
