"""``perception=truth``, and what every perception reports: the objects' count checked, their yaw, the detections.

``perception=truth`` is the simulator's ground truth (kept for tests and as the reference): the
objects as they are. :func:`detection_dicts` is the summary's ``online.perceived`` for any perception.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError
from lfd.params import Interval
from lfd.stages import Perception
from lfd.types import ObjectObservation

__all__ = ["TruthPerception", "detection_dicts", "check_count", "yaw_deg"]


class TruthPerception(Perception):
    """The simulator's ground truth (kept for tests and as the reference): the objects as they are.

    Parameters
    ----------
    max_objects : int, optional
        More objects than this is an error (the task cannot match them).
    """

    needs_cloud: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {"max_objects": [Interval(int, 1, None), None]}

    def __init__(self, max_objects: int | None = None) -> None:
        self.max_objects = max_objects

    def perceive(
        self, points: np.ndarray | None = None, *, truth: Sequence[ObjectObservation] | None = None
    ) -> tuple[ObjectObservation, ...]:
        if truth is None:
            raise DataError(
                "perception=truth has no truth to give: expected the simulator's objects, received only a cloud "
                "(a real camera or a file). Use perception=rgbd to find the objects in the cloud."
            )
        self.validate_params()
        out = tuple(truth)
        check_count(len(out), self.max_objects)
        self.detections_ = detection_dicts(out)
        return out


def check_count(n: int, max_objects: int | None) -> None:
    if max_objects is not None and n > max_objects:
        raise DataError(
            f"{n} objects found on the plane: expected at most perception.max_objects={max_objects}. Clear the "
            "table of other things, or narrow perception.workspace."
        )


def yaw_deg(obs: ObjectObservation) -> float:
    """The yaw (degrees) of an observation's pose about the world's z axis."""
    x, y, z, w = obs.pose[3:]
    return float(np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))


def detection_dicts(objects: Sequence[ObjectObservation]) -> list[dict[str, Any]]:
    """``{name, position, yaw_deg, size}`` of each object (the summary's ``online.perceived``)."""
    return [
        {"name": o.name, "position": o.pose[:3].tolist(), "yaw_deg": yaw_deg(o), "size": o.size.tolist()}
        for o in objects
    ]
