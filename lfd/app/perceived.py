"""What the online phase's perception saw, for the run log and ``summary.json``.

- ``online.perceived``: one ``{name, position, yaw_deg, size}`` per object seen (``yaw_deg`` null for an
  object that is not a box);
- ``online.perception.<object>.{position_error_m, yaw_error_deg, size_error_m}`` when the scene knows the
  truth (the simulator): the distance of the centres, the yaw difference modulo the box's symmetry
  (90 degrees for a square footprint, else 180), the largest extent error (footprint sides matched
  whichever is called x).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.stages import ScenePerception
from lfd.types import ObjectObservation

__all__ = ["perception_record", "summary_keys", "yaw_deg", "object_errors"]

_SQUARE_M = 0.005  # footprint sides closer than this: a square box (symmetric under a quarter turn)


def yaw_deg(pose: np.ndarray) -> float:
    """The angle (degrees) of a pose's x axis about the world's z axis."""
    x, y, z, w = np.asarray(pose, float)[3:]
    return float(np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def object_errors(seen: ObjectObservation, truth: ObjectObservation, yaw_defined: bool = True) -> dict[str, Any]:
    """``position_error_m``, ``yaw_error_deg`` (None when the object has no yaw), ``size_error_m``."""
    s, t = np.asarray(seen.size, float), np.asarray(truth.size, float)
    symmetry = 90.0 if abs(t[0] - t[1]) < _SQUARE_M else 180.0
    d = (yaw_deg(seen.pose) - yaw_deg(truth.pose)) % symmetry
    return {
        "position_error_m": float(np.linalg.norm(seen.pose[:3] - truth.pose[:3])),
        "yaw_error_deg": float(min(d, symmetry - d)) if yaw_defined else None,
        "size_error_m": float(max(np.max(np.abs(np.sort(s[:2]) - np.sort(t[:2]))), abs(s[2] - t[2]))),
    }


def perception_record(stage: ScenePerception, scene: Sequence[ObjectObservation], seed: int) -> dict[str, Any]:
    """``detections`` (every object), ``errors`` (by name, where the truth is known) and the camera's ``cloud``."""
    details = dict(stage.perception_details() or {})
    detections = details.get("detections") or [
        {"name": o.name, "position": o.pose[:3].tolist(), "yaw_deg": yaw_deg(o.pose), "size": o.size.tolist()}
        for o in scene
    ]
    truth_of = getattr(stage, "truth", None)
    truth = truth_of(seed=seed) if callable(truth_of) else None
    errors: dict[str, dict[str, Any]] = {}
    if truth:
        by_name = {o.name: o for o in truth}
        defined = {d["name"]: d.get("yaw_deg") is not None for d in detections}
        for obj in scene:
            if obj.name in by_name:
                errors[obj.name] = object_errors(obj, by_name[obj.name], defined.get(obj.name, True))
    return {"detections": detections, "errors": errors or None, "cloud": details.get("cloud")}


def summary_keys(record: dict[str, Any] | None) -> dict[str, Any]:
    """``perceived`` and, with the truth, ``perception`` for ``summary.json``'s ``online``."""
    if not record:
        return {}
    out: dict[str, Any] = {
        "perceived": [
            {
                "name": d["name"],
                "position": [float(v) for v in d["position"]],
                "yaw_deg": None if d.get("yaw_deg") is None else float(d["yaw_deg"]),
                "size": [float(v) for v in d["size"]],
            }
            for d in record["detections"]
        ]
    }
    if record.get("errors"):
        out["perception"] = record["errors"]
    return out
