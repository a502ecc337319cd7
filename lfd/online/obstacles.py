"""The obstacles of ``scene.obstacles``: read from the config, and refused where they overlap the task's objects.

Each obstacle is a box, ``{name, position: [x, y, z], size: [sx, sy, sz], yaw_deg}``:
``position`` is its centre in the world frame, ``yaw_deg`` its turn about z. They become
:class:`~lfd.types.ObjectObservation` like the perceived objects, and the executors keep
clear of them (:mod:`lfd.online.avoidance`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.types import ObjectObservation

__all__ = ["KEYS", "parse_obstacles", "check_obstacles", "overlap"]

KEYS = ("name", "position", "size", "yaw_deg")


def _vector(item: Mapping[str, Any], key: str, where: str, positive: bool = False) -> np.ndarray:
    value = item.get(key)
    try:
        out = np.array([float(v) for v in value], dtype=np.float64)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        out = np.zeros(0)
    if out.shape != (3,) or not np.isfinite(out).all() or (positive and (out <= 0).any()):
        need = "three positive numbers (metres)" if positive else "three finite numbers [x, y, z] (metres)"
        raise DataError(
            f"{where}: {key} must be {need}, received {value!r}. Example: scene.obstacles="
            "[{name: post, position: [0.7, 0.15, 0.85], size: [0.05, 0.05, 0.2], yaw_deg: 0}]"
        )
    return out


def parse_obstacles(items: Sequence[Mapping[str, Any]] | None) -> tuple[ObjectObservation, ...]:
    """The ``scene.obstacles`` config as boxes: ``{name, position: [x, y, z], size: [sx, sy, sz], yaw_deg}``.

    ``position`` is the box centre in the world frame, ``yaw_deg`` its turn about z (default 0).

    Raises
    ------
    DataError
        A missing or malformed key, an unknown key, a non-positive size, or two obstacles of one name.
    """
    out: list[ObjectObservation] = []
    for k, item in enumerate(items or ()):
        where = f"scene.obstacles[{k}]"
        if not isinstance(item, Mapping):
            raise DataError(
                f"{where} must be a mapping {{name, position, size, yaw_deg}}, received {item!r}. "
                "Write each obstacle as {name: post, position: [x, y, z], size: [sx, sy, sz], yaw_deg: 0}."
            )
        unknown = sorted(set(item) - set(KEYS))
        if unknown:
            raise DataError(f"{where} has unknown keys {unknown}: expected only {list(KEYS)}. Remove or rename them.")
        name = str(item.get("name") or f"obstacle_{k}")
        where = f"{where} ({name!r})"
        yaw_deg = item.get("yaw_deg", 0.0)
        if not isinstance(yaw_deg, (int, float)) or not np.isfinite(yaw_deg):
            raise DataError(f"{where}: yaw_deg must be a number of degrees, received {yaw_deg!r}. Use e.g. yaw_deg: 0.")
        q = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians(float(yaw_deg)))
        position, size = _vector(item, "position", where), _vector(item, "size", where, positive=True)
        if any(o.name == name for o in out):
            raise DataError(f"{where}: two obstacles are named {name!r}: expected distinct names. Rename one.")
        out.append(ObjectObservation(name, np.concatenate([position, q]), size))
    return tuple(out)


def overlap(a: ObjectObservation, b: ObjectObservation, margin: float) -> bool:
    """True when two boxes (z-turned) intersect, grown by ``margin`` (separating axes in the plane, then z)."""
    if abs(a.pose[2] - b.pose[2]) > (a.size[2] + b.size[2]) / 2 + margin:
        return False
    axes = []
    corners = []
    for box in (a, b):
        angle = float(np.arctan2(*quat.rotate(box.pose[3:], [1.0, 0.0, 0.0])[[1, 0]]))
        c, s = np.cos(angle), np.sin(angle)
        axes += [np.array([c, s]), np.array([-s, c])]
        half = box.size[:2] / 2 + margin / 2
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        corners.append(local @ np.array([[c, s], [-s, c]]) + box.pose[:2])
    for axis in axes:
        pa, pb = corners[0] @ axis, corners[1] @ axis
        if pa.max() < pb.min() or pb.max() < pa.min():
            return False
    return True


def check_obstacles(
    obstacles: Sequence[ObjectObservation], objects: Mapping[str, ObjectObservation], margin_m: float = 0.005
) -> None:
    """Refuse obstacles that overlap an object of the task (``objects``: label -> the perceived object).

    Raises
    ------
    DataError
        Naming the obstacle, the object and its labels.
    """
    for obstacle in obstacles:
        hit = {label: obj for label, obj in objects.items() if overlap(obstacle, obj, margin_m)}
        if hit:
            names = sorted({o.name for o in hit.values()})
            raise DataError(
                f"Obstacle {obstacle.name!r} at {np.round(obstacle.pose[:3], 3).tolist()} (size "
                f"{np.round(obstacle.size, 3).tolist()}) overlaps the task's object(s) {names} (labels "
                f"{sorted(hit)}): expected obstacles clear of the boxes the task picks and places. Move the "
                "obstacle in scene.obstacles, or remove it from the scene."
            )
