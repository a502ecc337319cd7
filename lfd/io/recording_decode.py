"""Reading an lfd recording file back exactly: every attachment checked against the manifest.

:func:`decode_recording` turns an already scanned file (:func:`lfd.io.mcap.check_readable`)
into its :class:`~lfd.types.Recording`: each array's SHA-256, dtype, shape and finiteness, and
the URDF's text, each refused with a :class:`~lfd.errors.DataError` that names the file and
the recording (the format is described in :mod:`lfd.io.recordings`).
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError
from lfd.io import mcap
from lfd.io.manifest import MANIFEST, URDF, Manifest, parse_manifest
from lfd.types import ArmStream, ObjectObservation, Recording

__all__ = ["decode_recording"]


def decode_recording(path: Path, contents: mcap.McapContents) -> Recording:
    """The recording in the already scanned lfd recording file ``path`` (every part checked, see the module)."""
    if MANIFEST not in contents.attachments:
        raise DataError(
            f"MCAP file {str(path)!r} is not an lfd recording: expected the attachment {MANIFEST!r}, received "
            f"the topics {sorted(contents.topics)} and attachments {sorted(contents.attachments)}. Read ROS 2 bags "
            "with the 'mcap' source (source=mcap) and write lfd recordings with lfd.io.recordings.save_recording."
        )
    man = parse_manifest(path, contents.attachments[MANIFEST], contents.metadata)
    where = f"Recording file {str(path)!r} (recording {man.name!r})"

    def listed(name: str, part: str, content: str) -> bytes:
        """The attachment ``name``, exactly as the manifest lists it (its SHA-256), or a DataError."""
        blob = contents.attachments.get(name)
        if blob is None or hashlib.sha256(blob).hexdigest() != man.sha256[name]:
            problem = "missing" if blob is None else "corrupt: its SHA-256 does not match the manifest"
            raise DataError(
                f"{where}: the {part} {name!r} is {problem}: expected the exact {content} listed in {MANIFEST}, "
                f"received {'nothing' if blob is None else f'{len(blob)} other bytes'}. Re-copy or re-record the file."
            )
        return blob

    def array(name: str, kind: str, shape: tuple[int | None, ...], why: str = "") -> np.ndarray:
        arr = mcap.npy_array(listed(name, "array", "array"), f"{where}: the array {name!r}")
        ok = arr.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, arr.shape))
        if arr.dtype.kind != kind or not ok:
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ("," * (len(shape) == 1)) + ")"
            dtype = {"f": "float", "b": "bool"}[kind]
            raise DataError(
                f"{where}: the array {name!r} has the wrong dtype or shape: expected a {dtype} array of shape "
                f"{want}{why}, received {arr.dtype} of shape {arr.shape}. Re-copy or re-record the file."
            )
        if kind == "f" and not np.isfinite(arr).all():  # lfd never writes one (write_recording refuses them)
            at = np.argwhere(~np.isfinite(arr))[0].tolist()
            raise DataError(
                f"{where}: the array {name!r} has a non-finite value (NaN or inf) at index {at}: expected finite "
                f"numbers, received {arr[tuple(at)]}. Re-copy or re-record the file."
            )
        return arr

    def text(name: str) -> str:
        try:
            return listed(name, "attachment", "text").decode("utf-8")
        except UnicodeDecodeError as exc:
            raise DataError(
                f"{where}: the attachment {name!r} is not UTF-8 text ({exc}): expected the robot's URDF. "
                "Re-copy or re-record the file."
            ) from exc

    try:
        recording = _recording(man, array)
    except DataError as exc:  # the data types' own checks: say which file
        if where in str(exc):
            raise
        raise DataError(f"{where}: {exc}") from exc
    if URDF in man.sha256:
        recording = dataclasses.replace(recording, robot_description=text(URDF))
    return recording


def _recording(man: Manifest, array: Any) -> Recording:
    arms = {}
    for arm in man.arms:
        t = array(f"arms/{arm}/t.npy", "f", (None,))
        n, why = len(t), f" with n = {len(t)} (the samples of 'arms/{arm}/t.npy')"
        joints_name = f"arms/{arm}/joints.npy"
        joints = array(joints_name, "f", (n, None), why) if joints_name in man.sha256 else None
        arms[arm] = ArmStream(
            t=t,
            pose=array(f"arms/{arm}/pose.npy", "f", (n, 7), why),
            gripper=array(f"arms/{arm}/gripper.npy", "b", (n,), why),
            joints=joints,
        )
    objects: tuple[ObjectObservation, ...] = ()
    if man.objects:
        k, why = len(man.objects), f" with n = {len(man.objects)} (the objects the manifest names)"
        poses, sizes = array("objects/pose.npy", "f", (k, 7), why), array("objects/size.npy", "f", (k, 3), why)
        objects = tuple(ObjectObservation(o, poses[i], sizes[i]) for i, o in enumerate(man.objects))
    return Recording(arms=arms, objects=objects, teacher=man.teacher, name=man.name, meta=man.meta)
