"""Bad MCAP files: lfd recording files (``kind="mcap"``) and ROS 2 bags (``kind="bag"``).

Byte-level damage hits mcap's own integrity checks (CRCs) first, so most generators work
one level up: the file is taken apart into its records, one part is tampered with (the
manifest's JSON, an array attachment with its SHA-256 made to match, a message's CDR
payload, a schema, log times, topics), and the file is written again with valid CRCs,
so that lfd's own checks are what stands between the damage and the user.

Readers: :func:`lfd.load_recordings` for recording files; for bags the ``mcap`` source
with the joint-state and objects topics (``lfd.create("source", "mcap", ...).load()``)
or :func:`lfd.load_recordings` with the default topics.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from tests.fuzz import BYTE_MUTATIONS, SCALE, Input, Kind, mutate_bytes
from tests.fuzz.files import HUGE, QUAT_SCALES, npy_bytes, reshaped, special_path, valid_recordings

Generator = Callable[[np.random.Generator, Path], Input]
MANIFEST = "lfd/recording.json"
DIGEST = "lfd/recording"  # metadata record with the manifest's SHA-256 (lfd.io.manifest)


# ------------------------------------------------------------------------------ records
@dataclass
class Parts:
    """An MCAP file taken apart: what is needed to write it again (the summary is rebuilt)."""

    profile: str = ""
    library: str = ""
    schemas: dict[int, tuple[str, str, bytes]] = field(default_factory=dict)  # id -> (name, encoding, data)
    channels: dict[int, tuple[str, int, str]] = field(default_factory=dict)  # id -> (topic, schema id, encoding)
    messages: list[list[Any]] = field(default_factory=list)  # [channel id, log ns, publish ns, data]
    attachments: list[list[Any]] = field(default_factory=list)  # [name, media type, data]
    metadata: list[list[Any]] = field(default_factory=list)  # [name, dict]


def take_apart(data: bytes) -> Parts:
    from mcap import records
    from mcap.stream_reader import StreamReader

    parts = Parts()
    for rec in StreamReader(io.BytesIO(data), skip_magic=False, emit_chunks=False).records:
        if isinstance(rec, records.Header):
            parts.profile, parts.library = rec.profile, rec.library
        elif isinstance(rec, records.Schema):
            parts.schemas[rec.id] = (rec.name, rec.encoding, rec.data)
        elif isinstance(rec, records.Channel):
            parts.channels[rec.id] = (rec.topic, rec.schema_id, rec.message_encoding)
        elif isinstance(rec, records.Message):
            parts.messages.append([rec.channel_id, rec.log_time, rec.publish_time, rec.data])
        elif isinstance(rec, records.Attachment):
            parts.attachments.append([rec.name, rec.media_type, rec.data])
        elif isinstance(rec, records.Metadata):
            parts.metadata.append([rec.name, dict(rec.metadata)])
    return parts


def put_together(parts: Parts, compression: str = "zstd", chunk_size: int = 1 << 20) -> bytes:
    from mcap.writer import CompressionType, Writer

    buf = io.BytesIO()
    w = Writer(buf, compression=CompressionType[compression.upper()], chunk_size=chunk_size)
    w.start(profile=parts.profile, library=parts.library)
    schema_ids = {sid: w.register_schema(*spec) for sid, spec in parts.schemas.items()}
    channel_ids = {
        cid: w.register_channel(topic, encoding, schema_ids.get(sid, 0))
        for cid, (topic, sid, encoding) in parts.channels.items()
    }
    for name, media, data in parts.attachments:
        w.add_attachment(create_time=0, log_time=0, name=name, media_type=media, data=data)
    for name, values in parts.metadata:
        w.add_metadata(name, values)
    for cid, log_ns, pub_ns, data in parts.messages:
        w.add_message(channel_ids.get(cid, cid), log_time=int(log_ns), data=data, publish_time=int(pub_ns))
    w.finish()
    return buf.getvalue()


def _write(folder: Path, name: str, data: bytes) -> Input:
    path = folder / name
    path.write_bytes(data)
    return Input(path, [path], [name])


def _folder_of(rng: np.random.Generator, folder: Path, made: Input, goods: list[bytes]) -> Input:
    """The bad file among good ones in a folder (store names, so that it is read in the store's order)."""
    files = list(made.files)
    for i, good in enumerate(goods):
        p = folder / f"rec-{i + 1:06d}-good.mcap"
        p.write_bytes(good)
        files.append(p)
    return Input(folder, files, made.names)


# ------------------------------------------------------------------------------ lfd recordings
@lru_cache(maxsize=16)
def recording_bytes(seed: int, n: int, joints: bool) -> bytes:
    from lfd.io.recordings import write_recording
    from tests.io.helpers import make_recording

    buf = io.BytesIO()
    write_recording(make_recording(seed, n=n, joints=joints), buf)
    return buf.getvalue()


def base_recording(rng: np.random.Generator) -> bytes:
    """A valid lfd recording file (one of a few cached ones: writing costs more than reading)."""
    return recording_bytes(int(rng.integers(4)), int(rng.choice([6, 12, 25])) * SCALE, bool(rng.random() < 0.5))


def _digest(parts: Parts, manifest: bytes, mode: str) -> None:
    """Make the manifest digest ``match`` the (tampered) manifest, stay ``stale``, or be ``gone`` (an old file)."""
    import hashlib

    if mode == "match":
        for entry in parts.metadata:
            if entry[0] == DIGEST:
                entry[1] = {**entry[1], "manifest_sha256": hashlib.sha256(manifest).hexdigest()}
    elif mode == "gone":
        parts.metadata = [m for m in parts.metadata if m[0] != DIGEST]


def _set_attachment(parts: Parts, name: str, data: bytes) -> None:
    for entry in parts.attachments:
        if entry[0] == name:
            entry[2] = data


def _attachment(parts: Parts, name: str) -> bytes:
    return next(e[2] for e in parts.attachments if e[0] == name)


def _rec_bytes(how: str) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        return _write(folder, "take.mcap", mutate_bytes(rng, base_recording(rng), how))

    return gen


def _manifest_bytes(rng: np.random.Generator, folder: Path) -> Input:
    """The manifest's bytes damaged (a flipped bit, a cut), the file's CRCs valid; the digest kept, forged or gone."""
    parts = take_apart(base_recording(rng))
    manifest = mutate_bytes(
        rng, _attachment(parts, MANIFEST), str(rng.choice(["flip", "truncate", "insert", "delete"]))
    )
    _set_attachment(parts, MANIFEST, manifest)
    _digest(parts, manifest, str(rng.choice(["match", "stale", "gone"])))
    return _write(folder, "take.mcap", put_together(parts))


def _deep(depth: int) -> str:
    """A placeholder that :func:`_manifest_json` replaces by JSON nested ``depth`` deep (json.dumps would recurse)."""
    return f"__deep_{depth}__"


ODD_VALUES: list[Any] = [
    None,
    True,
    0,
    -1,
    1.5,
    1e308,
    10**30,
    "",
    "x",
    "left",
    [],
    {},
    [1, 2],
    {"a": 1},
    "\x00",
    "\ud800",
]


def _tamper_json(rng: np.random.Generator, man: dict[str, Any]) -> Any:
    """One structural change to the manifest dict (keys, types, values, nesting)."""
    if not man:
        return {"schema_version": 1}
    key = str(rng.choice(sorted(man)))
    action = int(rng.integers(9))
    if action == 0:
        del man[key]
    elif action == 1:
        man[key] = ODD_VALUES[int(rng.integers(len(ODD_VALUES)))]
    elif action == 2:
        man["schema_version"] = ODD_VALUES[int(rng.integers(len(ODD_VALUES)))] if rng.random() < 0.5 else 2
    elif action == 3:  # arms that are not there, twice, or odd names
        man["arms"] = [str(rng.choice(["left", "right", "middle", "", "../x"])) for _ in range(int(rng.integers(0, 4)))]
    elif action == 4:
        man["objects"] = [*man.get("objects", []), "Z"] if rng.random() < 0.5 else []
    elif action == 5 and isinstance(man.get("sha256"), dict) and man["sha256"]:
        name = str(rng.choice(sorted(man["sha256"])))
        man["sha256"][name] = ODD_VALUES[int(rng.integers(len(ODD_VALUES)))] if rng.random() < 0.5 else "0" * 64
    elif action == 6:
        man["meta"] = _deep(int(rng.choice([50, 900, 5000])))  # recursion
    elif action == 7:
        return ODD_VALUES[int(rng.integers(len(ODD_VALUES)))] if rng.random() < 0.5 else [man]  # not a dict
    else:
        man[str(rng.choice(["extra", "name", "teacher"]))] = "y" * int(rng.choice([0, 10, 100_000]))
    return man


def _manifest_json(rng: np.random.Generator, folder: Path) -> Input:
    parts = take_apart(base_recording(rng))
    man = json.loads(_attachment(parts, MANIFEST))
    for _ in range(int(rng.integers(1, 3))):
        man = _tamper_json(rng, man) if isinstance(man, dict) else man
    text = json.dumps(man, allow_nan=True)
    for depth in (50, 900, 5000):
        text = text.replace(f'"{_deep(depth)}"', "[" * depth + "0" + "]" * depth)
    if rng.random() < 0.2:  # what json.dumps never writes: NaN, huge exponents, duplicate keys
        text = text.replace("1", str(rng.choice(["NaN", "Infinity", "1e999", "1", "-0"])), 1)
    manifest = text.encode("utf-8", "surrogatepass")
    _set_attachment(parts, MANIFEST, manifest)
    _digest(parts, manifest, str(rng.choice(["match", "match", "gone"])))
    return _write(folder, "take.mcap", put_together(parts))


def _forged_array(rng: np.random.Generator, blob: bytes) -> bytes:
    from lfd.io.mcap import npy_array

    a = npy_array(blob)
    action = int(rng.integers(8))
    if action == 0:
        return npy_bytes(reshaped(rng, a))
    if action == 1:
        dtype = str(rng.choice(["float32", "int64", "bool", "complex128", "<U4", "uint8", ">f8"]))
        with np.errstate(all="ignore"):
            return npy_bytes(a.astype(dtype))
    if action == 2:
        return npy_bytes(a.astype(object), allow_pickle=True)  # a pickle: never to be loaded
    if action == 3 and a.dtype.kind == "f" and a.size:
        b = a.copy().reshape(-1)
        b[int(rng.integers(b.size))] = rng.choice([np.nan, np.inf, -np.inf, *HUGE])
        return npy_bytes(b.reshape(a.shape))
    if action == 4 and a.dtype.kind == "f" and a.ndim == 2 and a.shape[1] == 7:
        b = a.copy()
        b[int(rng.integers(len(b))), 3:] *= rng.choice(QUAT_SCALES)
        return npy_bytes(b)
    if action == 5 and len(a) > 1:  # another length than the other arrays of the arm; t going backwards
        return npy_bytes(a[: int(rng.integers(0, len(a)))] if rng.random() < 0.5 else a[::-1].copy())
    if action == 6:
        return mutate_bytes(rng, blob, str(rng.choice(sorted(BYTE_MUTATIONS))), head=128)
    return npy_bytes(np.zeros((0,) + a.shape[1:], a.dtype)) if a.ndim else blob[:20]


def _array_forge(rng: np.random.Generator, folder: Path) -> Input:
    """An array attachment replaced, with its SHA-256 in the manifest (and the manifest's digest) made to match."""
    import hashlib

    parts = take_apart(base_recording(rng))
    man = json.loads(_attachment(parts, MANIFEST))
    name = str(rng.choice(sorted(man["sha256"])))
    blob = _forged_array(rng, _attachment(parts, name))
    _set_attachment(parts, name, blob)
    if rng.random() < 0.85:
        man["sha256"][name] = hashlib.sha256(blob).hexdigest()
    manifest = json.dumps(man).encode()
    _set_attachment(parts, MANIFEST, manifest)
    _digest(parts, manifest, "match")
    return _write(folder, "take.mcap", put_together(parts))


def _attachments(rng: np.random.Generator, folder: Path) -> Input:
    """Attachments missing, duplicated, renamed or added; the digest record missing; other compressions."""
    parts = take_apart(base_recording(rng))
    action = int(rng.integers(7))
    i = int(rng.integers(len(parts.attachments)))
    if action == 0:
        del parts.attachments[i]
    elif action == 1:
        parts.attachments.append(list(parts.attachments[i]))
    elif action == 2:
        parts.attachments[i][0] = str(rng.choice(["", "lfd/recording.JSON", "arms/left/t.npy", "../x"]))
    elif action == 3:
        parts.attachments.insert(0, [MANIFEST, "application/json", b"{}"])  # a second manifest, read first
    elif action == 4:
        parts.metadata = [[DIGEST, {"manifest_sha256": str(rng.choice(["", "0" * 64, "xyz"]))}]]
    elif action == 5:
        parts.attachments = []
    else:
        parts.messages = []
    compression = str(rng.choice(["zstd", "lz4", "none"]))
    return _write(
        folder, "take.mcap", put_together(parts, compression, chunk_size=int(rng.choice([64, 4096, 1 << 20])))
    )


def _not_mcap(rng: np.random.Generator, folder: Path) -> Input:
    choices: list[Callable[[], bytes]] = [
        lambda: b"",
        lambda: b"\x89MCAP0\r\n",
        lambda: b"\x89MCAP0\r\n" + bytes(rng.integers(0, 256, int(rng.integers(1, 300)), dtype=np.uint8)),
        lambda: npy_bytes(np.zeros((5, 7))),
        lambda: put_together(Parts()),  # a valid MCAP file with nothing in it
        lambda: put_together(Parts(profile="ros2")),
        lambda: bytes(rng.integers(0, 256, int(rng.integers(1, 2000)), dtype=np.uint8)),
        lambda: base_recording(rng)[:8] + base_recording(rng)[-8:],
    ]
    return _write(folder, "take.mcap", choices[int(rng.integers(len(choices)))]())


def _bomb(rng: np.random.Generator, folder: Path) -> Input:
    """A 301 MiB zstd chunk of zeros in a small file, its size declared truly, as 1000 bytes, or as 0."""
    from tests.fuzz import bombs

    return _write(folder, "take.mcap", bombs.mcap(str(rng.choice(["true", "small", "zero"]))))


def _rec_folder(rng: np.random.Generator, folder: Path) -> Input:
    gen = [_rec_bytes("flip"), _manifest_json, _array_forge, _manifest_bytes][int(rng.integers(4))]
    made = gen(rng, folder)
    goods = [recording_bytes(s, 12, False) for s in range(int(rng.integers(1, 3)))]
    return _folder_of(rng, folder, made, goods)


def recording_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _rec_bytes(how) for how in BYTE_MUTATIONS}
    gens.update(
        {
            "manifest-bytes": _manifest_bytes,
            "manifest-json": _manifest_json,
            "array": _array_forge,
            "attachments": _attachments,
            "not-mcap": _not_mcap,
            "bomb": _bomb,
            "folder": _rec_folder,
            "path": special_path(".mcap"),
        }
    )
    return gens


# ------------------------------------------------------------------------------ ROS 2 bags
SEP = "=" * 80
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
HEADER = f"MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n{SEP}\n{TIME}"
MSGDEFS = {
    "geometry_msgs/msg/PoseStamped": "\n".join(
        [
            "std_msgs/Header header",
            "geometry_msgs/Pose pose",
            SEP,
            HEADER,
            SEP,
            "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation",
            SEP,
            "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z",
            SEP,
            "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
        ]
    ),
    "std_msgs/msg/Bool": "bool data",
    "sensor_msgs/msg/JointState": "\n".join(
        [
            "std_msgs/Header header",
            "string[] name",
            "float64[] position",
            "float64[] velocity",
            "float64[] effort",
            SEP,
            HEADER,
        ]
    ),
    "std_msgs/msg/String": "string data",
}
TYPE_OF = {
    "/left/ee_pose": "geometry_msgs/msg/PoseStamped",
    "/right/ee_pose": "geometry_msgs/msg/PoseStamped",
    "/left/gripper": "std_msgs/msg/Bool",
    "/right/gripper": "std_msgs/msg/Bool",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/objects": "std_msgs/msg/String",
}
T0 = 1_700_000_000_000_000_000
OBJECTS = [
    {"name": "A", "pose": [0.1, 0.2, 0.3, 0, 0, 0, 1], "size": [0.05, 0.05, 0.1]},
    {"name": "C", "pose": [0.4, 0.0, 0.0, 0, 0, 0, 1], "size": [0.2, 0.2, 0.02]},
]


@lru_cache(maxsize=8)
def encoders(type_name: str, msgdef: str) -> Callable[[Any], bytes]:
    from mcap_ros2._dynamic import serialize_dynamic

    return serialize_dynamic(type_name, msgdef)[type_name]


def _header(ns: int) -> dict[str, Any]:
    return {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": "world"}


def pose_message(ns: int, p: np.ndarray) -> dict[str, Any]:
    return {
        "header": _header(int(ns)),
        "pose": {"position": dict(zip("xyz", map(float, p[:3]))), "orientation": dict(zip("xyzw", map(float, p[3:])))},
    }


@dataclass
class Bag:
    """A ROS 2 bag as Python messages, tampered with before it is encoded and written."""

    messages: list[list[Any]]  # [topic, log ns, message dict or raw bytes]
    types: dict[str, str] = field(default_factory=lambda: dict(TYPE_OF))
    msgdefs: dict[str, str] = field(default_factory=lambda: dict(MSGDEFS))
    profile: str = "ros2"
    encoding: str = "cdr"
    empty_topics: list[str] = field(default_factory=list)

    def encode(self, compression: str = "zstd") -> bytes:
        parts = Parts(profile=self.profile, library="lfd fuzz")
        sids: dict[str, int] = {}
        cids: dict[str, int] = {}
        for topic in [*dict.fromkeys(m[0] for m in self.messages), *self.empty_topics]:
            type_name = self.types.get(topic, "std_msgs/msg/String")
            if type_name not in sids:
                sids[type_name] = len(sids) + 1
                parts.schemas[sids[type_name]] = (type_name, "ros2msg", self.msgdefs.get(type_name, "").encode())
            cids[topic] = len(cids) + 1
            parts.channels[cids[topic]] = (topic, sids[type_name], self.encoding)
        for topic, ns, msg in self.messages:
            if isinstance(msg, (bytes, bytearray)):
                data = bytes(msg)
            else:
                type_name = self.types.get(topic, "std_msgs/msg/String")
                data = encoders(type_name, MSGDEFS[type_name])(msg)
            parts.messages.append([cids[topic], ns, ns, data])
        return put_together(parts, compression)


def base_bag(rng: np.random.Generator) -> Bag:
    """Both arms' poses every 10 ms, grippers closing, joint states of both arms, the objects."""
    from tests.fuzz.files import demo

    n = int(rng.integers(6, 25 * SCALE))
    ns = T0 + 5_000_000 + np.arange(n, dtype=np.int64) * 10_000_000
    messages: list[list[Any]] = []
    for arm in ("left", "right"):
        _, pose, grip = demo(rng, n)
        messages += [[f"/{arm}/ee_pose", int(t), pose_message(int(t), p)] for t, p in zip(ns, pose)]
        messages += [[f"/{arm}/gripper", int(ns[k]) - 1000, {"data": bool(grip[k])}] for k in (0, n // 3, 2 * n // 3)]
    names = [f"{a}_joint_{j}" for a in ("left", "right") for j in range(3)]
    for k in range(n // 2):
        messages.append(
            [
                "/joint_states",
                int(T0 + k * 20_000_000),
                {
                    "header": _header(0),
                    "name": names,
                    "position": rng.normal(size=6).tolist(),
                    "velocity": [],
                    "effort": [],
                },
            ]
        )
    messages.append(["/objects", T0, {"data": json.dumps(OBJECTS)}])
    messages.sort(key=lambda m: m[1])
    return Bag(messages)


def _pick(rng: np.random.Generator, bag: Bag, topic_prefix: str) -> list[Any]:
    candidates = [m for m in bag.messages if m[0].startswith(topic_prefix)]
    return candidates[int(rng.integers(len(candidates)))]


def _bag_bytes(how: str) -> Generator:
    def gen(rng: np.random.Generator, folder: Path) -> Input:
        return _write(folder, "bag.mcap", mutate_bytes(rng, base_bag(rng).encode(), how))

    return gen


def _payload(rng: np.random.Generator, folder: Path) -> Input:
    """CDR payloads damaged (the file's CRCs valid): the ROS 2 decoder meets the damage."""
    bag = base_bag(rng)
    prefix = str(rng.choice(["/left/ee_pose", "/right/gripper", "/joint_states", "/objects", "/"]))
    for _ in range(int(rng.integers(1, 4))):
        m = _pick(rng, bag, prefix)
        type_name = bag.types[m[0]]
        raw = encoders(type_name, MSGDEFS[type_name])(m[2]) if isinstance(m[2], dict) else m[2]
        m[2] = mutate_bytes(rng, raw)
    return _write(folder, "bag.mcap", bag.encode())


def _bag_values(rng: np.random.Generator, folder: Path) -> Input:
    """Poses with NaN, inf, huge positions, broken quaternions; gripper bytes that are not 0/1."""
    bag = base_bag(rng)
    m = _pick(rng, bag, str(rng.choice(["/left/ee_pose", "/right/ee_pose"])))
    action = int(rng.integers(4))
    pose = m[2]["pose"]
    if action == 0:
        pose["position"][str(rng.choice(list("xyz")))] = float(rng.choice([np.nan, np.inf, -np.inf, *HUGE]))
    elif action == 1:
        scale = float(rng.choice(QUAT_SCALES))
        pose["orientation"] = {k: v * scale for k, v in pose["orientation"].items()}
    elif action == 2:  # every orientation zero: a bag that never set them
        for msg in bag.messages:
            if msg[0].endswith("ee_pose"):
                msg[2]["pose"]["orientation"] = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}
    else:
        g = _pick(rng, bag, "/left/gripper")
        g[2] = bytes([0, 1, 0, 0, int(rng.integers(2, 256))])  # CDR header + a bool byte that is neither 0 nor 1
    return _write(folder, "bag.mcap", bag.encode())


def _bag_times(rng: np.random.Generator, folder: Path) -> Input:
    """Log times out of order, repeated, zero, at the end of uint64, or far apart."""
    bag = base_bag(rng)
    poses = [m for m in bag.messages if m[0] == "/left/ee_pose"]
    action = int(rng.integers(5))
    if action == 0:
        poses[0][1], poses[-1][1] = poses[-1][1], poses[0][1]
    elif action == 1:
        poses[1][1] = poses[0][1]
    elif action == 2:
        for m in poses:
            m[1] = int(rng.choice([0, T0]))
    elif action == 3:
        poses[-1][1] = 2**64 - 1
    else:
        poses[-1][1] = poses[-2][1] + int(rng.choice([10**18, 10**15, 1]))
    return _write(folder, "bag.mcap", bag.encode())


def _bag_topics(rng: np.random.Generator, folder: Path) -> Input:
    """Pose topics missing, empty, of another type; channels without a schema; another profile or encoding."""
    bag = base_bag(rng)
    action = int(rng.integers(7))
    topic = str(rng.choice(["/left/ee_pose", "/right/ee_pose", "/left/gripper", "/joint_states", "/objects"]))
    if action == 0:
        bag.messages = [m for m in bag.messages if m[0] != topic]
    elif action == 1:
        bag.messages = [m for m in bag.messages if m[0] != topic]
        bag.empty_topics = [topic]
    elif action == 2:  # another type on the topic, messages encoded with it
        other = str(rng.choice(["std_msgs/msg/Bool", "std_msgs/msg/String"]))
        bag.types[topic] = other
        for m in bag.messages:
            if m[0] == topic:
                m[2] = {"data": True} if other.endswith("Bool") else {"data": "x"}
    elif action == 3:
        bag.profile = str(rng.choice(["", "ros1", "x"]))
    elif action == 4:
        bag.encoding = str(rng.choice(["json", "ros1", "", "protobuf"]))
    elif action == 5:  # a type name that is not a ROS 2 type
        bag.types[topic] = str(rng.choice(["", "PoseStamped", "geometry_msgs/PoseStamped", "a/b/c/d"]))
        bag.msgdefs[bag.types[topic]] = MSGDEFS.get(TYPE_OF[topic], "")
        for m in bag.messages:
            if m[0] == topic:
                m[2] = encoders(TYPE_OF[topic], MSGDEFS[TYPE_OF[topic]])(m[2])
    else:
        bag.messages = bag.messages[: int(rng.integers(0, 3))]
    return _write(folder, "bag.mcap", bag.encode())


def _bag_schema(rng: np.random.Generator, folder: Path) -> Input:
    """A message definition that is broken, truncated, self-referencing, or of other types than the data."""
    bag = base_bag(rng)
    type_name = str(rng.choice(sorted(MSGDEFS)))
    text = MSGDEFS[type_name]
    bag.msgdefs[type_name] = str(
        rng.choice(
            [
                "",
                text[: int(rng.integers(len(text)))],
                "float64 x\nnot a definition !!",
                "std_msgs/Header header\n" + SEP + "\nMSG: std_msgs/Header\nstd_msgs/Header header",
                "string data\nstring data",
                "float32 data",
                "int64[99999999999] data",
                "bool data",
                "\x00\xff",
                text.replace("float64", "float32"),
            ]
        )
    )
    return _write(folder, "bag.mcap", bag.encode())


def _joint_message(rng: np.random.Generator) -> dict[str, Any]:
    names = [f"{a}_joint_{j}" for a in ("left", "right") for j in range(3)]
    position: list[float] = rng.normal(size=6).tolist()
    action = int(rng.integers(6))
    if action == 0:
        position = position[: int(rng.integers(0, 6))]
    elif action == 1:
        names = names[: int(rng.integers(0, 6))]
    elif action == 2:
        names = [str(rng.choice(["", "joint", "LEFT_joint_0", "left_joint_0"])) for _ in names]
    elif action == 3:
        position = [float(rng.choice([np.nan, np.inf, 1e308]))] * 6
    elif action == 4:
        names = [*names, *names]
        position = position * 2
    else:
        names = ["x" * 10_000] * 6
    return {"header": _header(0), "name": names, "position": position, "velocity": [], "effort": []}


def _bag_joints(rng: np.random.Generator, folder: Path) -> Input:
    bag = base_bag(rng)
    joint_messages = [m for m in bag.messages if m[0] == "/joint_states"]
    for m in joint_messages[: int(rng.integers(1, len(joint_messages) + 1))]:
        m[2] = _joint_message(rng)
    return _write(folder, "bag.mcap", bag.encode())


def _bag_objects(rng: np.random.Generator, folder: Path) -> Input:
    bag = base_bag(rng)
    o = json.loads(json.dumps(OBJECTS))
    choices: list[Callable[[], str]] = [
        lambda: "",
        lambda: "not json",
        lambda: json.dumps(OBJECTS)[: int(rng.integers(1, 40))],
        lambda: json.dumps({"name": "A"}),
        lambda: json.dumps([1, 2, 3]),
        lambda: json.dumps([{"name": "A"}]),
        lambda: json.dumps([{**o[0], "pose": [0.1, 0.2]}]),
        lambda: json.dumps([{**o[0], "pose": [float("nan")] * 7}]),
        lambda: json.dumps([{**o[0], "size": "big"}]),
        lambda: json.dumps([{**o[0], "pose": [[0.1] * 7]}]),
        lambda: json.dumps([{**o[0], "name": None}]),
        lambda: json.dumps([{**o[0], "pose": [1e308, 0, 0, 0, 0, 0, 1]}]),
        lambda: "[" * 100_000,
        lambda: json.dumps([o[0]] * 10_000),
        lambda: "1e999999",
        lambda: json.dumps([{**o[0], "pose": [0, 0, 0, 0, 0, 0, 0]}]),
    ]
    text = choices[int(rng.integers(len(choices)))]()
    for m in bag.messages:
        if m[0] == "/objects":
            m[2] = {"data": text}
    return _write(folder, "bag.mcap", bag.encode())


def _bag_folder(rng: np.random.Generator, folder: Path) -> Input:
    gen = [_bag_bytes("flip"), _payload, _bag_values, _bag_joints][int(rng.integers(4))]
    made = gen(rng, folder)
    goods = [base_bag(np.random.default_rng(s)).encode() for s in range(int(rng.integers(1, 3)))]
    return _folder_of(rng, folder, made, goods)


def bag_generators() -> dict[str, Generator]:
    gens: dict[str, Generator] = {f"bytes-{how}": _bag_bytes(how) for how in BYTE_MUTATIONS}
    gens.update(
        {
            "payload": _payload,
            "values": _bag_values,
            "times": _bag_times,
            "topics": _bag_topics,
            "schema": _bag_schema,
            "joints": _bag_joints,
            "objects": _bag_objects,
            "folder": _bag_folder,
        }
    )
    return {name: _with_reader(gen) for name, gen in gens.items()}


def _with_reader(gen: Generator) -> Generator:
    """Half the cases read through the mcap source with joints and objects, half through load_recordings."""

    def wrapped(rng: np.random.Generator, folder: Path) -> Input:
        made = gen(rng, folder)
        made.target = (made.target, "source" if rng.random() < 0.5 else "load")
        return made

    return wrapped


def read_bag(target: tuple[Path, str]) -> Any:
    path, how = target
    if how == "load":
        return lfd.load_recordings(path)
    source = lfd.create("source", "mcap", path=str(path), joint_states_topic="/joint_states", objects_topic="/objects")
    return source.load()


def kinds() -> dict[str, Kind]:
    return {
        "mcap": Kind("mcap", recording_generators(), lfd.load_recordings, valid_recordings),
        "bag": Kind("bag", bag_generators(), read_bag, valid_recordings),
    }
