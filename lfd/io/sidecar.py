"""Objects for recordings that cannot carry them: a sidecar file (JSON or YAML) beside the data.

A CSV or npy recording, or a bag without an objects topic, has no perceived objects, and
without them no task can be segmented. A sidecar says what the camera saw::

    # pouring.objects.yaml (beside pouring.csv), or objects.yaml for every file of a folder
    frame: world            # optional, informative
    objects:
      - {name: cup, position: [0.55, 0.10, 0.80], size: [0.08, 0.08, 0.12], yaw_deg: 0}
      - {name: bowl, pose: [0.60, -0.20, 0.78, 0, 0, 0, 1], size: [0.16, 0.16, 0.06]}

Each object has ``name``, ``size`` (m) and either ``pose`` (x, y, z, qx, qy, qz, qw) or
``position`` (x, y, z) with an optional ``yaw_deg``. A top-level list of objects is read
the same. The file is data, read with bounded work (:mod:`lfd.io.bounded`: at most
:data:`SIDECAR_MAX_BYTES`, plain YAML or JSON, never run) and of at most :data:`MAX_OBJECTS`
objects; each object's pose must be finite with a unit quaternion (within
:data:`QUATERNION_TOLERANCE`, then normalised) and its size finite and positive.

:func:`sidecar_for` finds the file of a recording: ``<stem>.objects.{yaml,yml,json}``
beside it, else ``objects.{yaml,yml,json}`` in its folder (or in a bag folder).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError
from lfd.quaternion import from_axis_angle
from lfd.types import ObjectObservation

__all__ = ["MAX_OBJECTS", "QUATERNION_TOLERANCE", "SIDECAR_MAX_BYTES", "SUFFIXES", "sidecar_for", "read_objects"]

SUFFIXES = (".yaml", ".yml", ".json")
#: the size limit of a sidecar file (1,000 objects in YAML flow style are ~70 kB)
SIDECAR_MAX_BYTES = 1 << 20
#: objects a sidecar may list (a camera's view of a work cell holds tens)
MAX_OBJECTS = 1000
#: how far a pose's quaternion norm may be from 1 (rounded numbers written by hand), as in scene files
QUATERNION_TOLERANCE = 0.05


def sidecar_for(data: Path) -> Path | None:
    """The sidecar file of the recording at ``data`` (a file or a bag folder), or None."""
    stem = data.name[: -len(data.suffix)] if data.suffix and data.is_file() else data.name
    folders = [data.parent] + ([data] if data.is_dir() else [])
    for folder in folders:
        for suffix in SUFFIXES:
            for candidate in (folder / f"{stem}.objects{suffix}", folder / f"objects{suffix}"):
                if candidate.is_file():
                    return candidate
    return None


def _object(item: Any, where: str) -> ObjectObservation:
    if not isinstance(item, Mapping) or "name" not in item or "size" not in item:
        raise DataError(
            f"{where}: expected an object {{name, size, pose or position, yaw_deg}}, received {str(item)[:120]!r}. "
            "Write e.g. {name: cup, position: [0.55, 0.1, 0.8], size: [0.08, 0.08, 0.12]}."
        )
    name = item["name"]
    if isinstance(name, bool) or not isinstance(name, str | int) or not str(name):
        raise DataError(
            f"{where}: its name is {str(name)[:60]!r}: expected a non-empty text. Name the object, e.g. name: cup."
        )
    try:
        if "pose" in item:
            pose = np.asarray(item["pose"], dtype=float)
        else:
            position = np.asarray(item["position"], dtype=float)
            yaw = np.radians(float(item.get("yaw_deg", 0.0)))
            if not np.isfinite(yaw):
                raise ValueError(f"yaw_deg is {item.get('yaw_deg')!r}, not a finite number of degrees")
            pose = np.concatenate([position, from_axis_angle([0.0, 0.0, 1.0], yaw)])
        obj = ObjectObservation(str(name), pose, np.asarray(item["size"], dtype=float))
    except (KeyError, TypeError, ValueError, DataError) as exc:
        raise DataError(
            f"{where} ({name!r}): {exc}. Expected pose [x, y, z, qx, qy, qz, qw] or position [x, y, z], "
            "and size [sx, sy, sz] in metres."
        ) from exc
    return _checked(obj, where)


def _checked(obj: ObjectObservation, where: str) -> ObjectObservation:
    """``obj`` with its quaternion normalised; DataError for a non-finite pose, a broken quaternion or a bad size."""
    if not np.isfinite(obj.pose).all():
        raise DataError(
            f"{where} ({obj.name!r}) has a pose that is not finite: expected finite numbers, received "
            f"{obj.pose.tolist()}. Fix the pose (or position and yaw_deg)."
        )
    norm = float(np.linalg.norm(obj.pose[3:]))
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise DataError(
            f"{where} ({obj.name!r}) has a broken quaternion: expected a unit quaternion (qx, qy, qz, qw), norm "
            f"1 within {QUATERNION_TOLERANCE}, received {obj.pose[3:].tolist()} of norm {norm:.3g}. Fix the "
            "pose, e.g. [x, y, z, 0, 0, 0, 1] for no rotation."
        )
    if not (np.isfinite(obj.size).all() and (obj.size > 0).all()):
        raise DataError(
            f"{where} ({obj.name!r}) has a bad size: expected three finite sizes above 0 (metres), received "
            f"{obj.size.tolist()}. Fix the size."
        )
    pose = np.concatenate([obj.pose[:3], obj.pose[3:] / norm])
    return ObjectObservation(obj.name, pose, obj.size)


def read_objects(path: Path) -> tuple[ObjectObservation, ...]:
    """The objects of a sidecar file (see the module docstring).

    Raises
    ------
    DataError
        The file cannot be read or parsed, crosses a bound, or an object is malformed (the message names the
        file and the object).
    """
    from lfd.io.bounded import read_json, read_yaml

    path = Path(path)
    read = read_json if path.suffix == ".json" else read_yaml
    data = read(path, "Objects file", SIDECAR_MAX_BYTES, "SIDECAR_MAX_BYTES")
    items = data.get("objects") if isinstance(data, Mapping) else data
    if not isinstance(items, list) or not items:
        raise DataError(
            f"Objects file {str(path)!r} holds no objects: expected a list under 'objects' (or a top-level list), "
            f"received {type(items).__name__}. List the objects the camera saw."
        )
    if len(items) > MAX_OBJECTS:
        raise DataError(
            f"Objects file {str(path)!r} lists {len(items)} objects: expected at most {MAX_OBJECTS} (MAX_OBJECTS), "
            "the objects a camera sees in a work cell. Check that this is the objects file meant, or shorten it."
        )
    objects = tuple(_object(item, f"Objects file {str(path)!r}, object {k}") for k, item in enumerate(items))
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise DataError(
            f"Objects file {str(path)!r} names an object twice ({sorted({n for n in names if names.count(n) > 1})}): "
            "expected distinct names. Rename them."
        )
    return objects
