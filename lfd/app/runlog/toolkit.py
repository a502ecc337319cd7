"""The run log's toolkit: what its step handlers draw with, and the registry of the handlers.

:class:`Toolkit` holds the writer and the timeline's cursor (:meth:`Toolkit.now`, module docstring of
:mod:`lfd.app.runlog.log`, "Clock") and draws JSON, time series and boxes; :class:`lfd.app.runlog.log.RunLog`
is the toolkit as an observer. A handler is a function ``(log, arm, outputs)`` registered with :func:`handles`
for steps of :data:`lfd.steps.STEPS`; the handlers are in :mod:`lfd.app.runlog.steps` (learning) and
:mod:`lfd.app.runlog.online` (the online phase and ``stage=correct``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np

from lfd.io import foxglove
from lfd.io.jsonable import jsonable
from lfd.steps import STEPS
from lfd.types import ObjectObservation, Recording

__all__ = [
    "Toolkit",
    "HANDLERS",
    "Handler",
    "handles",
    "N_STD",
    "DEFAULT_SIZE",
    "OBJECT_COLOR",
    "WHITE",
    "VIEW_RATE_HZ",
    "color_of",
]

N_STD = 2.0  # ellipsoids and tubes show +-2 standard deviations
DEFAULT_SIZE = (0.05, 0.05, 0.05)
OBJECT_COLOR = foxglove.color(0.9, 0.6, 0.1, 0.8)
WHITE = foxglove.color(1, 1, 1)
_ARM_COLOR = {"left": foxglove.color(0.2, 0.5, 1.0), "right": foxglove.color(1.0, 0.3, 0.3)}


def color_of(arm: str, alpha: float = 1.0) -> dict[str, float]:
    return {**_ARM_COLOR.get(arm, foxglove.color(0.6, 0.6, 0.6)), "a": alpha}


Handler = Callable[["Toolkit", str, dict[str, Any]], None]
#: step name -> the function that logs its outputs (every step of lfd.steps.STEPS has one)
HANDLERS: dict[str, Handler] = {}
_H = TypeVar("_H", bound=Handler)


def handles(*steps: str) -> Callable[[_H], _H]:
    """Register the decorated function as the run log's handler of ``steps``."""
    unknown = [s for s in steps if s not in STEPS]
    if unknown:
        raise KeyError(f"run-log handler for unknown step(s) {unknown}: expected names of lfd.steps.STEPS")

    def register(handler: _H) -> _H:
        for name in steps:
            HANDLERS[name] = handler
        return handler

    return register


VIEW_RATE_HZ = 30.0  # time series in the log are thinned to this rate (the exact data is elsewhere)


def _thin(rel_t: np.ndarray) -> np.ndarray:
    """Indices of samples at most VIEW_RATE_HZ apart, plus the last one."""
    if len(rel_t) == 0:
        return np.zeros(0, dtype=np.int64)
    slot = np.floor(rel_t * VIEW_RATE_HZ).astype(np.int64)
    first = np.flatnonzero(np.r_[True, slot[1:] != slot[:-1]])
    return np.unique(np.r_[first, len(rel_t) - 1].astype(np.int64))


def _steps(values: np.ndarray) -> np.ndarray:
    """Indices that draw a step signal exactly: the first and last samples, and both sides of each change."""
    if len(values) == 0:
        return np.zeros(0, dtype=np.int64)
    change = np.flatnonzero(values[1:] != values[:-1])
    return np.unique(np.r_[0, change, change + 1, len(values) - 1].astype(np.int64))


class Toolkit:
    """The handlers' toolkit on one writer (an MCAP file's, or the live stream's): a cursor on the timeline,
    JSON, series and boxes, and what the handlers remember between steps."""

    def __init__(self, writer: Any) -> None:
        self.writer = writer
        started = self.writer.origin_ns
        # the clock: monotonic (log times follow the order of events), counted from the writer's wall-clock origin
        self._clock0_ns = time.monotonic_ns() - (time.time_ns() - started)
        self.sizes: dict[str, np.ndarray] = {}  # object name -> box size, for the preview tracks
        self.robot_described = False  # /robot_description is written once, with the first preview

    def now(self) -> float:
        """The log time of this moment: seconds since the origin (exact to the nanosecond for days)."""
        return (time.monotonic_ns() - self._clock0_ns) / 1e9

    def json(self, topic: str, value: Any) -> None:
        self.writer.write(topic, "lfd.Json", self.now(), jsonable(value))

    def series(self, topic: str, t: np.ndarray, pose: np.ndarray, at: float | None = None) -> None:
        """A path (PosesInFrame) and PoseInFrame messages at up to VIEW_RATE_HZ of its time ``t``, all logged
        at ``at`` (default: now), the moment the series is known (module docstring, "Clock").

        The log is for viewing: the exact samples are in the recording files and
        the arrays; thinning a 125 Hz stream keeps the log small and fast to write.
        """
        at = self.now() if at is None else at
        rel = np.asarray(t, float) - float(t[0]) if len(t) else np.zeros(0)
        path = foxglove.poses_in_frame_encoded(at, pose, origin_ns=self.writer.origin_ns)
        self.writer.write_encoded(f"{topic}/path", "foxglove.PosesInFrame", at, path)
        keep = _thin(rel)
        poses = foxglove.poses_in_frame_json([at] * len(keep), np.asarray(pose)[keep], origin_ns=self.writer.origin_ns)
        for data in poses:
            self.writer.write_encoded(f"{topic}/ee_pose", "foxglove.PoseInFrame", at, data)

    def cubes(self, topic: str, objects: Sequence[ObjectObservation]) -> None:
        at = self.now()
        ents = [
            foxglove.entity(
                at,
                f"object/{o.name}",
                cubes=[foxglove.shape(o.pose, o.size, OBJECT_COLOR)],
                texts=[foxglove.text(o.pose, o.name, WHITE)],
            )
            for o in objects
        ]
        self.writer.write(topic, "foxglove.SceneUpdate", at, foxglove.scene_update(ents))
        self.sizes.update({o.name: o.size for o in objects})

    def recordings(self, prefix: str, recordings: Sequence[Recording]) -> None:
        """Each recording whole, as it is loaded: its objects, what it is, its paths and gripper signals."""
        for i, rec in enumerate(recordings):
            self.cubes(f"{prefix}/{i}/objects", rec.objects)
            self.json(
                f"{prefix}/{i}/info",
                {
                    "name": rec.name,
                    "teacher": rec.teacher,
                    "meta": rec.meta,
                    "arms": {a: len(s) for a, s in rec.arms.items()},
                },
            )
            for arm, s in rec.arms.items():
                at = self.now()
                self.series(f"{prefix}/{i}/{arm}", s.t, s.pose, at)
                keep = _steps(s.gripper)  # a step signal: its changes say everything
                for g in s.gripper[keep].tolist():
                    self.writer.write(f"{prefix}/{i}/{arm}/gripper", "lfd.Bool", at, {"data": bool(g)})
