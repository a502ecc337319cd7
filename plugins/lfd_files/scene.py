"""``scene=files``: the perceived scene of the online phase, read from a file (``scene=file``: lfd 0.1's name).

Two layouts:

- JSON: ``{"objects": [{"name": "A", "pose": [x, y, z, qx, qy, qz, qw], "size": [sx, sy, sz]}, ...]}``
  (or the bare list), metres and a scalar-last quaternion;
- MCAP: an lfd recording file; its objects as perceived at the start of the recording.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from lfd._version import deprecated
from lfd.errors import DataError
from lfd.stages import ScenePerception
from lfd.types import ObjectObservation

EXAMPLE = '{"objects": [{"name": "A", "pose": [0.65, 0.3, 0.78, 0, 0, 0, 1], "size": [0.06, 0.06, 0.06]}]}'


def _numbers(value: Any, n: int) -> np.ndarray | None:
    """``value`` as ``n`` finite floats, or None when it is not that (text, nested lists, NaN, ...)."""
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return out if out.shape == (n,) and np.isfinite(out).all() else None


def _object(path: Path, index: int, item: Any) -> ObjectObservation:
    if not isinstance(item, dict) or not {"name", "pose", "size"} <= set(item) or not isinstance(item["name"], str):
        raise DataError(
            f"Scene file {path.name}: object {index} is not understood: expected a mapping with keys "
            f"name (text), pose (7 numbers) and size (3 numbers), received {str(item)[:200]}. Example: {EXAMPLE}"
        )
    pose = _numbers(item["pose"], 7)
    if pose is None or abs(np.linalg.norm(pose[3:]) - 1.0) > 0.05:
        raise DataError(
            f"Scene file {path.name}: object {item['name']!r} has a broken pose: expected 7 finite numbers "
            f"(x, y, z, qx, qy, qz, qw) with a unit quaternion, received {str(item['pose'])[:200]}. Fix the pose."
        )
    size = _numbers(item["size"], 3)
    if size is None or (size <= 0).any():
        raise DataError(
            f"Scene file {path.name}: object {item['name']!r} has a broken size: expected 3 finite numbers above 0 "
            f"(the box's dimensions in metres), received {str(item['size'])[:200]}. Fix the size."
        )
    pose[3:] /= np.linalg.norm(pose[3:])
    return ObjectObservation(item["name"], pose, size)


def read_scene_json(path: Path) -> tuple[ObjectObservation, ...]:
    """Objects of a JSON scene file (see the module docstring)."""
    from lfd.io.bounded import read_json

    try:  # bounded: size, nesting and integers (a 100,000-deep file once ended in a RecursionError)
        data = read_json(path, "Scene file")
    except DataError as exc:
        raise DataError(f"{exc} Expected a file like {EXAMPLE}.") from exc
    items = data.get("objects") if isinstance(data, dict) else data
    if not isinstance(items, list) or not items:
        raise DataError(
            f"Scene file {path.name} lists no objects: expected a non-empty list under 'objects', "
            f"received {type(items).__name__}. Example: {EXAMPLE}"
        )
    return tuple(_object(path, i, item) for i, item in enumerate(items))


class FileScene(ScenePerception):
    """The scene as stored in a JSON file or an lfd recording (MCAP).

    Parameters
    ----------
    path : str
        The file.
    obstacles : list of dict, optional
        Boxes in the cell that the recordings never saw, ``{name, position, size, yaw_deg}``
        (:func:`lfd.online.obstacles.parse_obstacles`); the executor keeps clear of them.
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "path": [str, os.PathLike],
        "obstacles": [list, tuple, None],
    }

    def __init__(self, path: str = "???", obstacles: list | None = None) -> None:
        self.path = path
        self.obstacles = obstacles

    def perceive(self, *, seed: int = 0) -> tuple[ObjectObservation, ...]:
        path = Path(self.path)
        if not path.is_file():
            raise DataError(
                f"Scene file {path} does not exist: expected a JSON or MCAP file of perceived objects. "
                "Set scene.path=<file>."
            )
        if path.suffix.lower() == ".mcap":
            from lfd.io.recordings import read_recording

            objects = read_recording(path).objects
            if not objects:
                raise DataError(
                    f"Recording {path.name} holds no perceived objects: expected at least one. "
                    "Use a recording made with perception, or a JSON scene file."
                )
            return tuple(objects)
        return read_scene_json(path)


class OldNameFileScene(FileScene):
    """``scene=file``, lfd 0.1's name of ``scene=files``: the same scene, with a :class:`DeprecationWarning`."""

    def perceive(self, *, seed: int = 0) -> tuple[ObjectObservation, ...]:
        deprecated("scene=file", "scene=files (the same options)")
        return super().perceive(seed=seed)
