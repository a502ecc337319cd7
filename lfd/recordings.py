"""Recording files (one MCAP file per :class:`~lfd.types.Recording`), the store, ``load_recordings``.

A recording file is viewable in Foxglove and exact for lfd:

==========================  =======================  ===========================================
channel                     schema                   content
==========================  =======================  ===========================================
``/<arm>/ee_pose``          foxglove.PoseInFrame     one per sample, log time = recording ``t``
``/<arm>/path``             foxglove.PosesInFrame    the whole path, once
``/<arm>/gripper``          lfd.Bool                 ``{"data": bool}`` per sample
``/<arm>/joints``           lfd.JointState           ``{"position": [...]}`` per sample (if any)
``/scene/objects``          foxglove.SceneUpdate     one cube per object (pose and size)
``/objects``                lfd.Objects              ``[{"name", "pose", "size"}]``
``/lfd/recording``          lfd.Recording            teacher, name, meta, lfd version, schema version
==========================  =======================  ===========================================

The exact float64 arrays travel as ``.npy`` attachments (``arms/<arm>/t.npy``, ...)
listed with their SHA-256 in the ``lfd/recording.json`` attachment, so that
``read_recording(write_recording(rec))`` equals ``rec`` bit for bit. Log times
are ``t`` in nanoseconds, shifted by ``-min(t)`` only if a recording has negative times.
``meta`` must be plain JSON (str keys; tuples come back as lists).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import uuid
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO

import numpy as np

from lfd import mcapio
from lfd.errors import DataError, PluginError
from lfd.types import ArmStream, ObjectObservation, Recording

SCHEMA_VERSION = 1
MANIFEST = "lfd/recording.json"
_STORE_FILE = re.compile(r"^rec-(\d{6,})-.*\.mcap$")
_OBJECT_COLOR = mcapio.color(0.9, 0.6, 0.1, 0.8)


# ------------------------------------------------------------------- writing
def write_recording(rec: Recording, stream: IO[bytes]) -> None:
    """Write ``rec`` as one MCAP file to the binary ``stream`` (see the module docstring)."""
    from lfd import __version__

    try:
        meta_json = json.dumps(rec.meta)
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
    blobs = {name: mcapio.npy_bytes(a) for name, a in arrays.items()}
    header = {"schema_version": SCHEMA_VERSION, "lfd_version": __version__, "teacher": rec.teacher,
              "name": rec.name, "arms": list(rec.arms), "objects": [o.name for o in rec.objects]}
    manifest = {**header, "meta": json.loads(meta_json),
                "sha256": {n: hashlib.sha256(b).hexdigest() for n, b in blobs.items()}}

    w = mcapio.JsonMcapWriter(stream)
    w.attach(MANIFEST, json.dumps(manifest).encode(), "application/json")
    for name, blob in blobs.items():
        w.attach(name, blob, "application/x-npy")
    # MCAP log times are unsigned: shift only recordings that have negative times
    shift = -min(0.0, min((float(s.t.min()) for s in rec.arms.values() if len(s)), default=0.0))
    t0 = shift + min((float(s.t[0]) for s in rec.arms.values() if len(s)), default=0.0)
    w.write("/lfd/recording", "lfd.Recording", t0, mcapio.jsonable({**header, "meta": rec.meta}))
    objects = [{"name": o.name, "pose": o.pose, "size": o.size} for o in rec.objects]
    w.write("/objects", "lfd.Objects", t0, mcapio.jsonable(objects))
    cubes = [mcapio.entity(t0, f"object/{o.name}", cubes=[mcapio.shape(o.pose, o.size, _OBJECT_COLOR)],
                           texts=[mcapio.text(o.pose, o.name, mcapio.color(1, 1, 1))]) for o in rec.objects]
    w.write("/scene/objects", "foxglove.SceneUpdate", t0, mcapio.scene_update(cubes))
    for arm, s in rec.arms.items():
        if len(s):
            w.write(f"/{arm}/path", "foxglove.PosesInFrame", shift + s.t[0], mcapio.poses_in_frame(shift + s.t[0], s.pose))
        for i in range(len(s)):
            ti = shift + float(s.t[i])
            w.write(f"/{arm}/ee_pose", "foxglove.PoseInFrame", ti, mcapio.pose_in_frame(ti, s.pose[i]))
            w.write(f"/{arm}/gripper", "lfd.Bool", ti, {"data": bool(s.gripper[i])})
            if s.joints is not None:
                w.write(f"/{arm}/joints", "lfd.JointState", ti, {"position": mcapio.jsonable(s.joints[i])})
    w.finish()


def save_recording(rec: Recording, path: str | os.PathLike[str]) -> Path:
    """Write ``rec`` to a NEW file ``path`` (never overwrites: exclusive create)."""
    path = Path(path)
    with open(path, "xb") as f:
        write_recording(rec, f)
    return path


# ------------------------------------------------------------------- reading
def read_recording(path: str | os.PathLike[str]) -> Recording:
    """Read an lfd recording file exactly (see the module docstring)."""
    path = Path(path)
    return decode_recording(path, mcapio.check_readable(path))


def decode_recording(path: Path, contents: mcapio.McapContents) -> Recording:
    """The recording in the already scanned lfd recording file ``path``."""
    if MANIFEST not in contents.attachments:
        raise DataError(
            f"MCAP file {str(path)!r} is not an lfd recording: expected the attachment {MANIFEST!r}, received "
            f"the topics {sorted(contents.topics)} and attachments {sorted(contents.attachments)}. Read ROS 2 bags "
            "with the 'mcap' source (source=mcap) and write lfd recordings with lfd.recordings.save_recording."
        )
    man = json.loads(contents.attachments[MANIFEST])
    if man.get("schema_version", 0) > SCHEMA_VERSION:
        raise DataError(
            f"Recording file {str(path)!r} has schema version {man.get('schema_version')}: expected at most "
            f"{SCHEMA_VERSION}, received a newer file. Upgrade lfd to read it."
        )

    def array(name: str) -> np.ndarray:
        blob = contents.attachments.get(name)
        if blob is None or hashlib.sha256(blob).hexdigest() != man["sha256"].get(name):
            why = "missing" if blob is None else "its SHA-256 does not match the manifest (corrupt)"
            raise DataError(
                f"Recording file {str(path)!r}: the array {name!r} is {why}: expected the exact array listed "
                f"in {MANIFEST}, received {'nothing' if blob is None else f'{len(blob)} other bytes'}. Re-copy or "
                "re-record the file."
            )
        return mcapio.npy_array(blob)

    arms = {}
    for arm in man["arms"]:
        joints = array(f"arms/{arm}/joints.npy") if f"arms/{arm}/joints.npy" in man["sha256"] else None
        arms[arm] = ArmStream(t=array(f"arms/{arm}/t.npy"), pose=array(f"arms/{arm}/pose.npy"),
                              gripper=array(f"arms/{arm}/gripper.npy"), joints=joints)
    objects: tuple[ObjectObservation, ...] = ()
    if man["objects"]:
        poses, sizes = array("objects/pose.npy"), array("objects/size.npy")
        objects = tuple(ObjectObservation(n, poses[i], sizes[i]) for i, n in enumerate(man["objects"]))
    return Recording(arms=arms, objects=objects, teacher=man["teacher"], name=man["name"], meta=man["meta"])


def read_mcap(path: str | os.PathLike[str]) -> list[Recording]:
    """The recordings of one MCAP file: an lfd recording, or a ROS 2 bag (through the ``mcap`` source)."""
    path = Path(path)
    contents = mcapio.check_readable(path)
    if MANIFEST not in contents.attachments and contents.is_ros2:
        from lfd import plugins

        return plugins.create("source", "mcap", path=str(path)).load()
    return [decode_recording(path, contents)]


# --------------------------------------------------------------------- store
def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._")[:60] or "recording"


def store_order(p: Path) -> tuple[int, int, str]:
    """Sort key: store files (``rec-000007-...``) by index first, then any other file by name."""
    m = _STORE_FILE.match(p.name)
    return (0, int(m.group(1)), p.name) if m else (1, 0, p.name)


class RecordingStore:
    """A folder of recording files ``rec-000007-<name>.mcap``, appended to and never overwritten.

    Each file's index is claimed with an exclusive create of ``.claims/000007``
    before the file is written to a temp file and renamed into place, so two
    processes appending at the same time never clobber each other, and
    readers never see half-written files.

    Parameters
    ----------
    folder : path
        Created on the first :meth:`append`.
    """

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self._path = Path(folder)

    @property
    def path(self) -> Path:
        return self._path

    def files(self) -> list[Path]:
        """The store's recording files, in the order they were appended."""
        if not self._path.is_dir():
            return []
        return sorted((p for p in self._path.iterdir() if _STORE_FILE.match(p.name)), key=store_order)

    def __len__(self) -> int:
        return len(self.files())

    def __repr__(self) -> str:
        return f"RecordingStore({str(self._path)!r})"

    def _claim(self) -> int:
        claims = self._path / ".claims"
        claims.mkdir(parents=True, exist_ok=True)
        taken = [int(p.name) for p in claims.iterdir() if p.name.isdigit()]
        taken += [store_order(p)[1] for p in self.files()]
        index = max(taken, default=0) + 1
        while True:
            try:
                with open(claims / f"{index:06d}", "xb"):
                    return index
            except FileExistsError:  # another process took it first: try the next one
                index += 1

    def append(self, recordings: Iterable[Recording]) -> list[Path]:
        """Write each recording as a new file; return their paths."""
        written = []
        for rec in recordings:
            index = self._claim()
            final = self._path / f"rec-{index:06d}-{_slug(rec.name)}.mcap"
            tmp = self._path / f".tmp-{index:06d}-{uuid.uuid4().hex}.mcap"
            try:
                with open(tmp, "xb") as f:
                    write_recording(rec, f)
                    f.flush()
                    os.fsync(f.fileno())
                try:
                    os.link(tmp, final)  # fails instead of overwriting, should a claim ever be lost
                except FileExistsError:
                    raise
                except OSError:  # no hard links on this file system: the claim alone keeps names unique
                    os.replace(tmp, final)
            finally:
                tmp.unlink(missing_ok=True)
            written.append(final)
        return written

    def load(self) -> list[Recording]:
        """Every stored recording, in the order they were appended."""
        return [read_recording(p) for p in self.files()]


# ----------------------------------------------------------- load_recordings
def _files_source(path: Path) -> list[Recording]:
    from lfd import plugins

    sources = plugins.available("source")
    if "files" not in sources:
        raise PluginError(
            f"Cannot read {str(path)!r}: it is not an MCAP file, and the 'files' source that reads npy/csv/mat "
            f"files is not available (expected 'files' among the sources, received {sources}). Install lfd with its "
            "built-in plugins (pip install lfd), or convert the data to lfd recordings (MCAP)."
        )
    return plugins.create("source", "files", path=str(path)).load()


def load_recordings(path: str | os.PathLike[str]) -> list[Recording]:
    """The recordings in a file or folder, whatever wrote them.

    ``.mcap`` files are lfd recordings or ROS 2 bags (the ``mcap`` source with
    its default topics); a folder holding ``.mcap`` files yields those, in the
    store's order (``rec-000001-...`` first, then by name). Anything else (npy,
    csv, mat files or folders) goes to the ``files`` source.
    """
    from lfd.validation import check_recordings

    path = Path(path)
    if not path.exists():
        raise DataError(
            f"Cannot load recordings from {str(path)!r}: expected an existing file or folder, received a path "
            "that does not exist. Check the path (source.path / paths.recordings)."
        )
    if path.is_dir():
        mcaps = sorted((p for p in path.iterdir() if p.suffix == ".mcap" and not p.name.startswith(".")), key=store_order)
        recs = [r for p in mcaps for r in read_mcap(p)] if mcaps else _files_source(path)
    elif path.suffix == ".mcap":
        recs = read_mcap(path)
    else:
        recs = _files_source(path)
    check_recordings(recs)
    return recs


def recordings_equal(a: Sequence[Recording], b: Sequence[Recording]) -> bool:
    """True when both lists hold the same recordings bit for bit (arrays compared by bytes and dtype)."""
    def same(x: np.ndarray | None, y: np.ndarray | None) -> bool:
        return (x is None and y is None) or (x is not None and y is not None and x.dtype == y.dtype
                                             and x.shape == y.shape and x.tobytes() == y.tobytes())

    def rec_equal(r: Recording, s: Recording) -> bool:
        return (r.teacher == s.teacher and r.name == s.name and r.meta == s.meta and list(r.arms) == list(s.arms)
                and all(same(getattr(r.arms[k], f), getattr(s.arms[k], f))
                        for k in r.arms for f in ("t", "pose", "gripper", "joints"))
                and len(r.objects) == len(s.objects)
                and all(o.name == p.name and same(o.pose, p.pose) and same(o.size, p.size)
                        for o, p in zip(r.objects, s.objects)))

    return len(a) == len(b) and all(rec_equal(r, s) for r, s in zip(a, b))
