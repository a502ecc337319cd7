"""The run log: one MCAP file of what every stage received and produced, viewable in Foxglove.

:class:`RunLog` is a pluggy observer (``lfd_step_start`` / ``_end`` / ``_error``).
Register it with the plugin manager for a run, then :meth:`RunLog.close` it (or use
``with RunLog(path) as log:``).

Clock
-----
Every message is logged when it happened: its log time (and its ``timestamp``, where its
schema has one) is the wall-clock time at which lfd knew it, in integer nanoseconds. The run's
wall-clock start is the ``origin_ns`` of the ``lfd.run`` metadata record, and later times come
from a monotonic clock counted from it, so that log times in a file follow the order things
happened, whatever the system clock does meanwhile:

- a step's start and end (``foxglove.Log`` on ``/lfd/log``) and Python's log records of the run
  are logged as they happen;
- a step's outputs are logged as the step ends (when they exist), the decision (``/confirm``)
  as it is made;
- a time series (each recording, the aligned demonstrations, the GMR trajectory, the preview and
  the execution) is logged whole, at the moment it is known: all its messages share that one log
  time, in sample order. Its own times (a recording's ``t``, a plan's ``t = 0 .. T``) are data, not
  log times: in the arrays of its ``lfd.Json`` message (``t``, ``frame_times_s`` in
  ``/<preview|execute>/report``) and, for each preview and execution frame, in the ``plan_t_s``
  metadata of its ``SceneUpdate`` entities. A preview is a prediction made before the person
  decides: logging its frame at ``t`` seconds ahead would date a prediction in the future, after
  the decision it informed. Foxglove draws each series whole (its ``path``); the animation is
  ``preview.gif`` and the console's timeline.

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
``/learn``, ``/figures``. Every step of :data:`lfd.steps.STEPS` has a handler (:data:`HANDLERS`).
"""

from __future__ import annotations

import os
import time
from typing import Any

from lfd.app.runlog import online, steps  # noqa: F401 (their handlers register in HANDLERS)
from lfd.app.runlog.toolkit import HANDLERS, Toolkit
from lfd.errors import LfdError
from lfd.hookspecs import hookimpl
from lfd.io import foxglove
from lfd.io.jsonable import jsonable
from lfd.io.mcap import JsonMcapWriter

__all__ = ["RunLog"]


def _scalars(values: dict[str, Any]) -> dict[str, Any]:
    return {k: jsonable(v) for k, v in values.items() if v is None or isinstance(v, (str, bool, int, float))}


class RunLog(Toolkit):
    """Writes the steps of one run to the MCAP file ``path`` (created or replaced).

    The hooks hand each step's outputs to its handler in :data:`lfd.app.runlog.toolkit.HANDLERS`,
    which draws with the toolkit's methods (a cursor on the timeline, series, cubes).
    """

    def __init__(self, path: str | os.PathLike[str], writer: Any = None) -> None:
        """Open ``path`` as an MCAP file, or, with ``writer``, hand every message to it (lfd.app.runlog.live)."""
        self.path = os.fspath(path)
        self._file: Any = None
        if writer is None:
            self._file = open(self.path, "wb")  # noqa: SIM115 (open for the run, closed by close())
            # the log's times start at the run's wall-clock time (exact, in integer ns)
            writer = JsonMcapWriter(self._file, origin_ns=time.time_ns())
        super().__init__(writer)
        started = self.writer.origin_ns
        self.writer.metadata(
            "lfd.run",
            {"started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "timeline": "wall-clock", "origin_ns": str(started)},
        )
        self._started: dict[str, float] = {}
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

    def _log(self, stage: str, level: str, message: str) -> None:
        if self.closed:
            raise LfdError(
                f"RunLog {self.path!r} is closed: expected an open run log for stage {stage!r}, received hook "
                "calls after close(). Unregister the run log from the plugin manager before closing it."
            )
        at = self.now()
        self.writer.write("/lfd/log", "foxglove.Log", at, foxglove.log_msg(at, level, message, f"lfd.{stage}"))

    def log_record(self, logger: str, level: str, message: str) -> None:
        """A Python log record of the run (``lfd.repairs``, ``lfd.observers``, ...) as a ``/lfd/log`` message."""
        level = level if level in foxglove.LOG_LEVELS else "error" if level == "critical" else "info"
        at = self.now()
        self.writer.write("/lfd/log", "foxglove.Log", at, foxglove.log_msg(at, level, message, logger))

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
