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
the same. The file is data: it is parsed with ``yaml.safe_load`` / ``json``, never run.

:func:`sidecar_for` finds the file of a recording: ``<stem>.objects.{yaml,yml,json}``
beside it, else ``objects.{yaml,yml,json}`` in its folder (or in a bag folder).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataError
from lfd.quaternion import from_axis_angle
from lfd.types import ObjectObservation

__all__ = ["SUFFIXES", "sidecar_for", "read_objects"]

SUFFIXES = (".yaml", ".yml", ".json")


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
    try:
        if "pose" in item:
            pose = np.asarray(item["pose"], dtype=float)
        else:
            position = np.asarray(item["position"], dtype=float)
            yaw = np.radians(float(item.get("yaw_deg", 0.0)))
            pose = np.concatenate([position, from_axis_angle([0.0, 0.0, 1.0], yaw)])
        return ObjectObservation(str(item["name"]), pose, np.asarray(item["size"], dtype=float))
    except (KeyError, TypeError, ValueError, DataError) as exc:
        raise DataError(
            f"{where} ({item.get('name')!r}): {exc}. Expected pose [x, y, z, qx, qy, qz, qw] or position [x, y, z], "
            "and size [sx, sy, sz] in metres."
        ) from exc


def read_objects(path: Path) -> tuple[ObjectObservation, ...]:
    """The objects of a sidecar file (see the module docstring).

    Raises
    ------
    DataError
        The file cannot be read or parsed, or an object is malformed (the message names the file and the object).
    """
    import yaml

    try:
        text = Path(path).read_text()
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, ValueError, yaml.YAMLError) as exc:
        raise DataError(
            f"Objects file {str(path)!r} cannot be read ({type(exc).__name__}: {str(exc)[:160]}): expected JSON or "
            "YAML with a list of objects (see lfd.io.sidecar). Fix the file or remove it."
        ) from exc
    items = data.get("objects") if isinstance(data, Mapping) else data
    if not isinstance(items, list) or not items:
        raise DataError(
            f"Objects file {str(path)!r} holds no objects: expected a list under 'objects' (or a top-level list), "
            f"received {type(items).__name__}. List the objects the camera saw."
        )
    objects = tuple(_object(item, f"Objects file {str(path)!r}, object {k}") for k, item in enumerate(items))
    names = [o.name for o in objects]
    if len(set(names)) != len(names):
        raise DataError(
            f"Objects file {str(path)!r} names an object twice ({sorted({n for n in names if names.count(n) > 1})}): "
            "expected distinct names. Rename them."
        )
    return objects
