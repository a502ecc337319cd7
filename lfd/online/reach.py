"""Is a matched scene within what the task's model can reach? (the refusals of matching)

Two limits, each named in the refusal:

- **the robot's workspace**: an executor that knows its robot declares, per arm,
  the base (3,) and the reach (m) of the tool flange from it
  (:meth:`lfd.stages.Executor.workspace`). A box that an arm works on (its labels
  start with the arm's name, ``left_pick_1``) is within reach when the flange,
  with the tool pointing down onto the box's top face (``tool_m`` above it), is
  at most ``reach_m`` from the arm's base. Executors without a robot model
  declare none, and nothing is checked.
- **the demonstrations' spread**: a box further than ``margin_m``
  (:data:`EXTRAPOLATION_MARGIN_M`) from where the demonstrations had it is
  beyond what the adaptation was shown (the task keeps one perceived pose per
  object, from its reference recordings).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfd.types import ObjectObservation, StoredObject

__all__ = ["EXTRAPOLATION_MARGIN_M", "refusals", "arms_of"]

#: the farthest (m) a box may stand from its demonstrated place before matching refuses the scene
EXTRAPOLATION_MARGIN_M = 0.40


def arms_of(labels: Sequence[str], arms: Sequence[str]) -> list[str]:
    """The arms (of ``arms``) that work on an object with ``labels`` (``left_pick_1`` -> ``left``)."""
    return [arm for arm in arms if any(label.startswith(f"{arm}_") for label in labels)]


def _xyz(values: Any) -> str:
    return "[" + ", ".join(f"{v:.2f}" for v in np.asarray(values, float)) + "]"


def refusals(
    objects: Sequence[StoredObject],
    seen: Sequence[ObjectObservation],
    workspace: Mapping[str, Mapping[str, Any]] | None,
    margin_m: float | None = EXTRAPOLATION_MARGIN_M,
) -> list[str]:
    """Why the scene objects ``seen`` (one per task object of ``objects``) are beyond reach; empty when none is.

    ``workspace`` maps each arm to ``{"base": (3,), "reach_m", "tool_m", "robot"}``; None skips that check.
    ``margin_m`` None skips the spread check.
    """
    out = []
    for obj, box in zip(objects, seen):
        name = f"{'/'.join(obj.labels)} ({box.name!r})"
        if margin_m is not None:
            moved = float(np.linalg.norm(box.pose[:2] - np.asarray(obj.position, float)[:2]))
            if moved > margin_m:
                out.append(
                    f"beyond the demonstrations' spread: {name} stands {moved:.2f} m from where the demonstrations "
                    f"had it ({_xyz(obj.position[:2])}), more than the margin of {margin_m:.2f} m "
                    "(EXTRAPOLATION_MARGIN_M) within which the task is adapted"
                )
        for arm in arms_of(obj.labels, list(workspace or {})):
            info = (workspace or {})[arm]
            base = np.asarray(info["base"], float)
            flange = box.pose[:3] + [0.0, 0.0, float(box.size[2]) / 2.0 + float(info.get("tool_m", 0.0))]
            distance = float(np.linalg.norm(flange - base))
            if distance > float(info["reach_m"]):
                out.append(
                    f"outside the robot's workspace: {name} at {_xyz(box.pose[:3])} puts the {arm} arm's flange "
                    f"{distance:.2f} m from its base at {_xyz(base)}, and the {info.get('robot', 'robot')} reaches "
                    f"{float(info['reach_m']):.2f} m"
                )
    return out
