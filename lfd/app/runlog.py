"""The run log: one MCAP file of what every stage received and produced, viewable in Foxglove.

:class:`RunLog` is a pluggy observer (``lfd_step_start`` / ``_end`` / ``_error``).
Register it with the plugin manager for a run, then :meth:`RunLog.close` it (or use
``with RunLog(path) as log:``).

Timeline convention
-------------------
The log's clock starts at 0 (the wall-clock start of the run is in the ``lfd.run``
metadata record) and runs on a *cursor*, not on the wall clock, so that Foxglove
can scrub through every trajectory at its own speed (and float seconds stay
exact to the nanosecond):

- events (``foxglove.Log`` on ``/lfd/log``) and results without a time axis
  (matrices, the selection, the GMM, the scene, the match, the decision) are
  stamped at the cursor;
- time series (each recording, the aligned demonstrations, the GMR trajectory,
  the preview and execution frames) start at the cursor and keep their own
  relative times (``t - t[0]``); the cursor then moves past the series plus a
  one-second gap, so that series never overlap. Recordings follow one another;
  the aligned reference and partners share one window (they are aligned).

Channels (``<i>`` = index in load order, ``<arm>`` = left/right)
----------------------------------------------------------------
``/recordings/<i>/<arm>/{ee_pose,path,gripper}``, ``/recordings/<i>/{objects,info}`` (stage ``load``;
``/acquire`` for ``acquire``: the new files and what they hold, since each is an MCAP file of its own),
``/<arm>/distances``, ``/<arm>/selection``,
``/<arm>/aligned/<role>/{path,ee_pose}``, ``/<arm>/aligned``, ``/<arm>/gmm``, ``/<arm>/gmm/ellipsoids``
(2-sigma ellipsoids of the position part), ``/<arm>/gmr/{path,ee_pose,covariance}``, ``/<arm>/gmr``,
``/segmentation``, ``/segmentation/objects``, ``/library``, ``/scene``, ``/scene/objects``,
``/scene/obstacles`` and ``/scene/obstacles_list`` (with ``scene.obstacles``), ``/match``,
``/<preview|execute>/{scene,report,tf}``, ``/<preview|execute>/<arm>/{ee_pose,path}``,
``/<preview|execute>/<arm>/avoidance/{learned_path,bent_path}`` (an arm bent around obstacles),
``/correct`` and ``/correct/<arm>/{path,ee_pose}`` (``stage=correct``), ``/confirm``,
``/learn``, ``/figures``. Every step of :data:`lfd.hookspecs.STEPS` has a handler (:data:`HANDLERS`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.app.runlog_steps import HANDLERS, N_STD, OBJECT_COLOR, WHITE
from lfd.errors import LfdError
from lfd.hookspecs import hookimpl
from lfd.io import foxglove
from lfd.io.mcap import JsonMcapWriter
from lfd.types import ObjectObservation, Recording

__all__ = ["RunLog", "N_STD", "GAP_S", "VIEW_RATE_HZ"]

GAP_S = 1.0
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


def _scalars(values: dict[str, Any]) -> dict[str, Any]:
    return {k: foxglove.jsonable(v) for k, v in values.items() if v is None or isinstance(v, (str, bool, int, float))}


class RunLog:
    """Writes the steps of one run to the MCAP file ``path`` (created or replaced).

    The hooks hand each step's outputs to its handler in :data:`lfd.app.runlog_steps.HANDLERS`;
    the methods below are the handlers' toolkit (a cursor on the timeline, series, cubes).
    """

    def __init__(self, path: str | os.PathLike[str], writer: Any = None) -> None:
        """Open ``path`` as an MCAP file, or, with ``writer``, hand every message to it (lfd.app.live)."""
        self.path = os.fspath(path)
        self._file: Any = None
        if writer is None:
            self._file = open(self.path, "wb")  # noqa: SIM115 (open for the run, closed by close())
            # the log's times start at the run's wall-clock time (exact, in integer ns)
            writer = JsonMcapWriter(self._file, origin_ns=time.time_ns())
        self.writer = writer
        started = self.writer.origin_ns
        self.writer.metadata(
            "lfd.run",
            {"started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "timeline": "cursor", "origin_ns": str(started)},
        )
        self._cursor = 0.0
        self._started: dict[str, float] = {}
        self.sizes: dict[str, np.ndarray] = {}  # object name -> box size, for the preview tracks
        self.robot_described = False  # /robot_description is written once, with the first preview
        self.closed = False

    # ------------------------------------------------------------ plumbing
    def close(self) -> None:
        """Finish the MCAP file (idempotent)."""
        if not self.closed:
            self.writer.finish()
            if self._file is not None:
                self._file.close()
            self.closed = True

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def now(self, dt: float = 0.0) -> float:
        return self._cursor + dt

    def advance(self, duration: float) -> None:
        self._cursor += max(0.0, float(duration)) + GAP_S

    def json(self, topic: str, value: Any, dt: float = 0.0) -> None:
        self.writer.write(topic, "lfd.Json", self.now(dt), foxglove.jsonable(value))

    def _log(self, stage: str, level: str, message: str) -> None:
        if self.closed:
            raise LfdError(
                f"RunLog {self.path!r} is closed: expected an open run log for stage {stage!r}, received hook "
                "calls after close(). Unregister the run log from the plugin manager before closing it."
            )
        self.writer.write(
            "/lfd/log", "foxglove.Log", self.now(), foxglove.log_msg(self.now(), level, message, f"lfd.{stage}")
        )

    def log_record(self, logger: str, level: str, message: str) -> None:
        """A Python log record of the run (``lfd.repairs``, ``lfd.observers``, ...) as a ``/lfd/log`` message."""
        level = level if level in foxglove.LOG_LEVELS else "error" if level == "critical" else "info"
        self.writer.write("/lfd/log", "foxglove.Log", self.now(), foxglove.log_msg(self.now(), level, message, logger))

    @staticmethod
    def _label(stage: str, inputs: dict[str, Any]) -> str:
        return f"{stage} (arm={inputs['arm']})" if "arm" in inputs else stage

    # --------------------------------------------------------------- hooks
    @hookimpl
    def lfd_step_start(self, step: str, inputs: dict[str, Any]) -> None:
        extra = {k: v for k, v in _scalars(inputs).items() if k != "arm"}
        self._log(step, "info", f"{self._label(step, inputs)} started {extra or ''}".rstrip())
        self._started[step] = time.perf_counter()

    @hookimpl
    def lfd_step_end(self, step: str, inputs: dict[str, Any], outputs: dict[str, Any]) -> None:
        try:
            handler = HANDLERS.get(step)
            if handler is not None:
                handler(self, inputs.get("arm", "arm"), outputs)
            else:  # a step announced by someone else's code: its scalars, and the types of the rest
                scalars = _scalars(outputs)
                self.json(
                    f"/{step}",
                    {
                        "outputs": scalars,
                        "other": {k: type(v).__name__ for k, v in outputs.items() if k not in scalars},
                    },
                )
        except Exception as exc:  # an observer must never break the run it observes
            self._log(step, "warning", f"could not log the outputs of {step}: {type(exc).__name__}: {exc}")
        seconds = time.perf_counter() - self._started.pop(step, time.perf_counter())
        self._log(step, "info", f"{self._label(step, inputs)} finished in {seconds:.3f} s")

    @hookimpl
    def lfd_step_error(self, step: str, inputs: dict[str, Any], error: BaseException) -> None:
        self._started.pop(step, None)
        self._log(step, "error", f"{self._label(step, inputs)} failed: {type(error).__name__}: {error}")

    # ------------------------------------------------------ time series
    def series(self, topic: str, t: np.ndarray, pose: np.ndarray) -> float:
        """A path (PosesInFrame) and PoseInFrame messages at up to VIEW_RATE_HZ; returns the duration.

        The log is for viewing: the exact samples are in the recording files and
        the arrays; thinning a 125 Hz stream keeps the log small and fast to write.
        """
        rel = np.asarray(t, float) - float(t[0]) if len(t) else np.zeros(0)
        self.writer.write(
            f"{topic}/path", "foxglove.PosesInFrame", self.now(), foxglove.poses_in_frame(self.now(), pose)
        )
        keep = _thin(rel)
        times = [self.now(dt) for dt in rel[keep].tolist()]
        poses = foxglove.poses_in_frame_json(times, np.asarray(pose)[keep], origin_ns=self.writer.origin_ns)
        for at, data in zip(times, poses):
            self.writer.write_encoded(f"{topic}/ee_pose", "foxglove.PoseInFrame", at, data)
        return float(rel[-1]) if len(rel) else 0.0

    def cubes(self, topic: str, objects: Sequence[ObjectObservation]) -> None:
        ents = [
            foxglove.entity(
                self.now(),
                f"object/{o.name}",
                cubes=[foxglove.shape(o.pose, o.size, OBJECT_COLOR)],
                texts=[foxglove.text(o.pose, o.name, WHITE)],
            )
            for o in objects
        ]
        self.writer.write(topic, "foxglove.SceneUpdate", self.now(), foxglove.scene_update(ents))
        self.sizes.update({o.name: o.size for o in objects})

    def recordings(self, prefix: str, recordings: Sequence[Recording]) -> None:
        """Each recording in its own window of the timeline, one after the other."""
        for i, rec in enumerate(recordings):
            longest = 0.0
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
                longest = max(longest, self.series(f"{prefix}/{i}/{arm}", s.t, s.pose))
                keep = _steps(s.gripper)  # a step signal: its changes say everything
                for dt, g in zip((s.t - s.t[0])[keep].tolist(), s.gripper[keep].tolist()):
                    self.writer.write(f"{prefix}/{i}/{arm}/gripper", "lfd.Bool", self.now(dt), {"data": bool(g)})
            self.advance(longest)
