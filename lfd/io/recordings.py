"""Recording files: one MCAP file per :class:`~lfd.types.Recording`, exact and viewable in Foxglove.

A recording file is viewable in Foxglove and exact for lfd:

==========================  ========================  ===========================================
channel                     schema                    content
==========================  ========================  ===========================================
``/<arm>/ee_pose``          foxglove.PoseInFrame      one per sample, log time = start + ``t``
``/<arm>/path``             foxglove.PosesInFrame     the whole path, once
``/<arm>/gripper``          lfd.Bool                  ``{"data": bool}`` per sample
``/<arm>/joints``           lfd.JointState            ``{"position": [...]}`` per sample (if any)
``/scene/objects``          foxglove.SceneUpdate      one cube per object (pose and size)
``/objects``                lfd.Objects               ``[{"name", "pose", "size"}]``
``/lfd/recording``          lfd.Recording             teacher, name, meta, versions, its date
``/robot_description``      std_msgs/String           ``{"data": <URDF>}``, once (if the source knows it)
``/<arm>/robot``            foxglove.FrameTransforms  the arm's joint transforms, at most 30 Hz
``/robot``                  foxglove.FrameTransforms  the URDF's other joints (mounts, tools), once
==========================  ========================  ===========================================

The robot's topics need the URDF (``Recording.robot_description``) and, for ``/<arm>/robot``, the
names of the joint columns in ``meta["joint_names"][arm]``.

The exact float64 arrays travel as ``.npy`` attachments (``arms/<arm>/t.npy``, ...)
listed with their SHA-256 in the ``lfd/recording.json`` attachment (the manifest),
so that ``read_recording(write_recording(rec))`` equals ``rec`` bit for bit. The
manifest's own SHA-256 is in the metadata record ``lfd/recording``. Reading checks
both digests, every key of the manifest, every array's header, dtype and shape
(:mod:`lfd.io.manifest`, :mod:`lfd.io.npy`): a damaged or forged file ends in one
:class:`~lfd.errors.DataError` that names the file and the recording. ``meta`` must be
plain JSON (str keys; tuples come back as lists).

Dates. A file is dated when its recording was made: every log time, ``timestamp`` and
attachment time is the recording's start plus ``t`` (shifted by ``-min(t)`` only if a
recording has negative times), in integer nanoseconds. The start is
``meta["recorded_at_ns"]``, the Unix time of ``t = 0``, when the source knows it (the
simulated teachers take the wall clock as they start recording; the ``mcap`` source takes
a ROS 2 bag's first stamp when its stamps are wall-clock times), else the moment the file
is written (an import of relative times: ``files``, ``lerobot``, a bag in simulated time).
``/lfd/recording`` says which (``recorded_at_ns``, ``dated_by``: ``recording`` or ``import``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

from lfd import _version
from lfd.errors import DataError
from lfd.io import foxglove, mcap
from lfd.io.jsonable import jsonable
from lfd.io.manifest import DIGEST_METADATA, MANIFEST, SCHEMA_VERSION, URDF, digest
from lfd.io.recording_decode import decode_recording
from lfd.io.urdf_joints import robot_transforms
from lfd.types import Recording

__all__ = [
    "SCHEMA_VERSION",
    "MANIFEST",
    "RECORDED_AT",
    "write_recording",
    "recorded_at",
    "save_recording",
    "read_recording",
    "decode_recording",
    "is_lfd_recording",
    "recordings_equal",
]

RECORDED_AT = "recorded_at_ns"  # meta key: the Unix time of the recording's t = 0, integer nanoseconds
_LATEST_NS = 2**62  # the year 2116: past it, log times would overflow MCAP's unsigned 64-bit times

_OBJECT_COLOR = foxglove.color(0.9, 0.6, 0.1, 0.8)


# ------------------------------------------------------------------- writing
def write_recording(rec: Recording, stream: IO[bytes]) -> None:
    """Write ``rec`` as one MCAP file to the binary ``stream`` (see the module docstring)."""
    try:
        meta_json = json.dumps(rec.meta, allow_nan=False)  # the Foxglove messages are strict JSON
    except (TypeError, ValueError) as exc:
        raise DataError(
            f"Recording {rec.name!r} has a meta that is not JSON-serialisable ({exc}): expected plain "
            f"str/int/float/bool/None/list/dict values, received {type(rec.meta).__name__} {rec.meta!r:.200}. "
            "Convert arrays to lists and objects to str before storing."
        ) from exc
    arrays: dict[str, np.ndarray] = {}
    for arm, s in rec.arms.items():
        arrays.update({f"arms/{arm}/t.npy": s.t, f"arms/{arm}/pose.npy": s.pose, f"arms/{arm}/gripper.npy": s.gripper})
        if s.joints is not None:
            arrays[f"arms/{arm}/joints.npy"] = s.joints
    if rec.objects:
        arrays["objects/pose.npy"] = np.stack([o.pose for o in rec.objects])
        arrays["objects/size.npy"] = np.stack([o.size for o in rec.objects])
    for name, a in arrays.items():
        if a.dtype.kind == "f" and not np.isfinite(a).all():
            at = np.argwhere(~np.isfinite(a))[0].tolist()
            raise DataError(
                f"Recording {rec.name!r} cannot be written: its {name[:-4]!r} has a non-finite value (NaN or inf) at "
                f"index {at}: expected finite numbers (Foxglove's JSON has no NaN), received {a[tuple(at)]}. "
                "Drop or interpolate the broken samples before storing."
            )
    blobs = {name: mcap.npy_bytes(a) for name, a in arrays.items()}
    if rec.robot_description:  # listed with its SHA-256 like the arrays: read back exactly, or refused
        blobs[URDF] = rec.robot_description.encode()
    header = {
        "schema_version": SCHEMA_VERSION,
        "lfd_version": _version.__version__,
        "teacher": rec.teacher,
        "name": rec.name,
        "arms": list(rec.arms),
        "objects": [o.name for o in rec.objects],
    }
    manifest = {
        **header,
        "meta": json.loads(meta_json),
        "sha256": {n: hashlib.sha256(b).hexdigest() for n, b in blobs.items()},
    }

    origin_ns, dated_by = recorded_at(rec)
    w = mcap.JsonMcapWriter(stream, origin_ns=origin_ns)
    manifest_bytes = json.dumps(manifest).encode()
    w.attach(MANIFEST, manifest_bytes, "application/json")
    w.metadata(DIGEST_METADATA, {"manifest_sha256": digest(manifest_bytes)})
    for name, blob in blobs.items():
        w.attach(name, blob, "application/xml" if name == URDF else "application/x-npy")
    # MCAP log times are unsigned: shift only recordings that have negative times
    shift = -min(0.0, min((float(s.t.min()) for s in rec.arms.values() if len(s)), default=0.0))
    t0 = shift + min((float(s.t[0]) for s in rec.arms.values() if len(s)), default=0.0)
    dated = {RECORDED_AT: origin_ns, "dated_by": dated_by}
    w.write("/lfd/recording", "lfd.Recording", t0, jsonable({**header, **dated, "meta": rec.meta}))
    objects = [{"name": o.name, "pose": o.pose, "size": o.size} for o in rec.objects]
    w.write("/objects", "lfd.Objects", t0, jsonable(objects))
    if rec.robot_description:  # Foxglove's 3D panel: a URDF layer on this topic shows the robot
        w.write("/robot_description", "std_msgs/String", t0, {"data": rec.robot_description})
        given = rec.meta.get("joint_names")
        names: dict[str, Any] = given if isinstance(given, dict) else {}
        moving = {  # the arms whose joint angles have names: their joints' transforms move the model
            arm: (shift + s.t, s.joints, names[arm])
            for arm, s in rec.arms.items()
            if s.joints is not None and isinstance(names.get(arm), list) and len(names[arm]) == s.joints.shape[1]
        }
        for topic, ti, message in robot_transforms(rec.robot_description, moving) if moving else []:
            w.write(topic, "foxglove.FrameTransforms", ti, message)
    cubes = [
        foxglove.entity(
            t0,
            f"object/{o.name}",
            cubes=[foxglove.shape(o.pose, o.size, _OBJECT_COLOR)],
            texts=[foxglove.text(o.pose, o.name, foxglove.color(1, 1, 1))],
        )
        for o in rec.objects
    ]
    w.write("/scene/objects", "foxglove.SceneUpdate", t0, foxglove.scene_update(cubes))
    for arm, s in rec.arms.items():
        if len(s):
            w.write(
                f"/{arm}/path", "foxglove.PosesInFrame", shift + s.t[0], foxglove.poses_in_frame(shift + s.t[0], s.pose)
            )
        times = (shift + s.t).tolist()
        poses = foxglove.poses_in_frame_json(times, s.pose, origin_ns=origin_ns)  # stamps already dated
        joints = None if s.joints is None else s.joints.tolist()
        for i, ti in enumerate(times):  # no stamps in lfd's own messages: encoded here, not walked for them
            w.write_encoded(f"/{arm}/ee_pose", "foxglove.PoseInFrame", ti, poses[i])
            w.write_encoded(f"/{arm}/gripper", "lfd.Bool", ti, b'{"data":true}' if s.gripper[i] else b'{"data":false}')
            if joints is not None:
                w.write_encoded(f"/{arm}/joints", "lfd.JointState", ti, _compact({"position": joints[i]}))
    w.finish()


def _compact(value: Any) -> bytes:
    return json.dumps(value, separators=(",", ":"), allow_nan=False).encode()


def recorded_at(rec: Recording) -> tuple[int, str]:
    """When ``rec``'s ``t = 0`` was, in Unix integer nanoseconds, and who says so (``"recording"`` or ``"import"``).

    ``meta["recorded_at_ns"]`` when the source knows it (the simulated teachers, ROS 2 bags with
    wall-clock stamps), else now: the moment the recording is written (imported) into a file.
    """
    given = rec.meta.get(RECORDED_AT)
    if given is None:
        return time.time_ns(), "import"
    if isinstance(given, bool) or not isinstance(given, int) or not 0 <= given <= _LATEST_NS:
        raise DataError(
            f"Recording {rec.name!r} has a meta[{RECORDED_AT!r}] lfd cannot date it by: expected the Unix time of its "
            f"t = 0 in integer nanoseconds (0 to {_LATEST_NS}), received {type(given).__name__} {given!r:.100}. "
            f"Set it to an int such as time.time_ns() at the recording's start, or remove it (the file is then "
            "dated when it is written)."
        )
    return given, "recording"


def save_recording(rec: Recording, path: str | os.PathLike[str]) -> Path:
    """Write ``rec`` to a NEW file ``path`` (never overwrites: exclusive create; removed again if writing fails)."""
    path = Path(path)
    with open(path, "xb") as f:
        try:
            write_recording(rec, f)
        except BaseException:
            path.unlink(missing_ok=True)  # our own half-written file, never someone else's (exclusive create)
            raise
    return path


# ------------------------------------------------------------------- reading
def read_recording(path: str | os.PathLike[str]) -> Recording:
    """Read an lfd recording file exactly (see the module docstring)."""
    path = Path(path)
    return decode_recording(path, mcap.check_readable(path))


def is_lfd_recording(contents: mcap.McapContents) -> bool:
    """True when a scanned MCAP file is an lfd recording (it carries lfd's manifest)."""
    return MANIFEST in contents.attachments


def recordings_equal(a: Sequence[Recording], b: Sequence[Recording]) -> bool:
    """True when both lists hold the same recordings bit for bit (arrays compared by bytes and dtype)."""

    def same(x: np.ndarray | None, y: np.ndarray | None) -> bool:
        return (x is None and y is None) or (
            x is not None and y is not None and x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
        )

    def rec_equal(r: Recording, s: Recording) -> bool:
        return (
            r.teacher == s.teacher
            and r.name == s.name
            and r.meta == s.meta
            and r.robot_description == s.robot_description
            and list(r.arms) == list(s.arms)
            and all(
                same(getattr(r.arms[k], f), getattr(s.arms[k], f))
                for k in r.arms
                for f in ("t", "pose", "gripper", "joints")
            )
            and len(r.objects) == len(s.objects)
            and all(
                o.name == p.name and same(o.pose, p.pose) and same(o.size, p.size) for o, p in zip(r.objects, s.objects)
            )
        )

    return len(a) == len(b) and all(rec_equal(r, s) for r, s in zip(a, b))
