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
``/acquire`` for ``acquire``: the new files and what they hold, since each is an MCAP file of its own), ``/<arm>/distances``, ``/<arm>/selection``,
``/<arm>/aligned/<role>/{path,ee_pose}``, ``/<arm>/aligned``, ``/<arm>/gmm``, ``/<arm>/gmm/ellipsoids``
(2-sigma ellipsoids of the position part), ``/<arm>/gmr/{path,ee_pose,covariance}``, ``/<arm>/gmr``,
``/segmentation``, ``/segmentation/objects``, ``/library``, ``/scene``, ``/scene/objects``, ``/match``,
``/<preview|execute>/{scene,report,tf}``, ``/<preview|execute>/<arm>/{ee_pose,path}``, ``/confirm``,
``/learn``, ``/figures``. Every step of :data:`lfd.hookspecs.STEPS` has a handler (:data:`HANDLERS`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lfd import quaternion
from lfd.io import foxglove
from lfd.io.mcap import JsonMcapWriter
from lfd.errors import LfdError
from lfd.hookspecs import STEPS, hookimpl
from lfd.types import POSE_DIMS, ObjectObservation, Recording

GAP_S = 1.0
VIEW_RATE_HZ = 30.0  # time series in the log are thinned to this rate (the exact data is elsewhere)
N_STD = 2.0  # ellipsoids and tubes show +-2 standard deviations
DEFAULT_SIZE = (0.05, 0.05, 0.05)
_ARM_COLOR = {"left": foxglove.color(0.2, 0.5, 1.0), "right": foxglove.color(1.0, 0.3, 0.3)}
_OBJECT_COLOR = foxglove.color(0.9, 0.6, 0.1, 0.8)
_WHITE = foxglove.color(1, 1, 1)


#: step name -> the RunLog method that logs its outputs (every step of lfd.hookspecs.STEPS has one)
HANDLERS: dict[str, Callable[[RunLog, str, dict[str, Any]], None]] = {}


def handles(*steps: str) -> Callable[[Callable[[RunLog, str, dict[str, Any]], None]],
                                      Callable[[RunLog, str, dict[str, Any]], None]]:
    """Register the decorated method as the run log's handler of ``steps``."""
    unknown = [s for s in steps if s not in STEPS]
    if unknown:
        raise KeyError(f"run-log handler for unknown step(s) {unknown}: expected names of lfd.hookspecs.STEPS")

    def register(method: Callable[[RunLog, str, dict[str, Any]], None]) -> Callable[[RunLog, str, dict[str, Any]], None]:
        for name in steps:
            HANDLERS[name] = method
        return method

    return register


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


def _color(arm: str, alpha: float = 1.0) -> dict[str, float]:
    return {**_ARM_COLOR.get(arm, foxglove.color(0.6, 0.6, 0.6)), "a": alpha}


def _scalars(values: dict[str, Any]) -> dict[str, Any]:
    return {k: foxglove.jsonable(v) for k, v in values.items() if v is None or isinstance(v, (str, bool, int, float))}


class RunLog:
    """Writes the stage hooks of one run to the MCAP file ``path`` (created or replaced)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        self._file = open(self.path, "wb")
        self._writer = JsonMcapWriter(self._file)
        self._writer.metadata("lfd.run", {"started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "timeline": "cursor"})
        self._cursor = 0.0
        self._started: dict[str, float] = {}
        self._sizes: dict[str, np.ndarray] = {}  # object name -> box size, for the preview tracks
        self.closed = False

    # ------------------------------------------------------------ plumbing
    def close(self) -> None:
        """Finish the MCAP file (idempotent)."""
        if not self.closed:
            self._writer.finish()
            self._file.close()
            self.closed = True

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _now(self, dt: float = 0.0) -> float:
        return self._cursor + dt

    def _advance(self, duration: float) -> None:
        self._cursor += max(0.0, float(duration)) + GAP_S

    def _json(self, topic: str, value: Any, dt: float = 0.0) -> None:
        self._writer.write(topic, "lfd.Json", self._now(dt), foxglove.jsonable(value))

    def _log(self, stage: str, level: str, message: str) -> None:
        if self.closed:
            raise LfdError(
                f"RunLog {self.path!r} is closed: expected an open run log for stage {stage!r}, received hook "
                "calls after close(). Unregister the run log from the plugin manager before closing it."
            )
        self._writer.write("/lfd/log", "foxglove.Log", self._now(), foxglove.log_msg(self._now(), level, message,
                                                                                    f"lfd.{stage}"))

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
            HANDLERS[step](self, inputs.get("arm", "arm"), outputs)
        except Exception as exc:  # an observer must never break the run it observes
            self._log(step, "warning", f"could not log the outputs of {step}: {type(exc).__name__}: {exc}")
        seconds = time.perf_counter() - self._started.pop(step, time.perf_counter())
        self._log(step, "info", f"{self._label(step, inputs)} finished in {seconds:.3f} s")

    @hookimpl
    def lfd_step_error(self, step: str, inputs: dict[str, Any], error: BaseException) -> None:
        self._started.pop(step, None)
        self._log(step, "error", f"{self._label(step, inputs)} failed: {type(error).__name__}: {error}")

    # ------------------------------------------------------ time series
    def _series(self, topic: str, t: np.ndarray, pose: np.ndarray) -> float:
        """A path (PosesInFrame) and PoseInFrame messages at up to VIEW_RATE_HZ; returns the duration.

        The log is for viewing: the exact samples are in the recording files and
        the arrays; thinning a 125 Hz stream keeps the log small and fast to write.
        """
        rel = np.asarray(t, float) - float(t[0]) if len(t) else np.zeros(0)
        self._writer.write(f"{topic}/path", "foxglove.PosesInFrame", self._now(), foxglove.poses_in_frame(self._now(), pose))
        keep = _thin(rel)
        for dt, p in zip(rel[keep].tolist(), np.asarray(pose)[keep].tolist()):
            self._writer.write(f"{topic}/ee_pose", "foxglove.PoseInFrame", self._now(dt),
                               foxglove.pose_in_frame(self._now(dt), p))
        return float(rel[-1]) if len(rel) else 0.0

    def _cubes(self, topic: str, objects: Sequence[ObjectObservation]) -> None:
        ents = [foxglove.entity(self._now(), f"object/{o.name}", cubes=[foxglove.shape(o.pose, o.size, _OBJECT_COLOR)],
                              texts=[foxglove.text(o.pose, o.name, _WHITE)]) for o in objects]
        self._writer.write(topic, "foxglove.SceneUpdate", self._now(), foxglove.scene_update(ents))
        self._sizes.update({o.name: o.size for o in objects})

    def _recordings(self, prefix: str, recordings: Sequence[Recording]) -> None:
        """Each recording in its own window of the timeline, one after the other."""
        for i, rec in enumerate(recordings):
            longest = 0.0
            self._cubes(f"{prefix}/{i}/objects", rec.objects)
            self._json(f"{prefix}/{i}/info", {"name": rec.name, "teacher": rec.teacher, "meta": rec.meta,
                                              "arms": {a: len(s) for a, s in rec.arms.items()}})
            for arm, s in rec.arms.items():
                longest = max(longest, self._series(f"{prefix}/{i}/{arm}", s.t, s.pose))
                keep = _steps(s.gripper)  # a step signal: its changes say everything
                for dt, g in zip((s.t - s.t[0])[keep].tolist(), s.gripper[keep].tolist()):
                    self._writer.write(f"{prefix}/{i}/{arm}/gripper", "lfd.Bool", self._now(dt), {"data": bool(g)})
            self._advance(longest)

    # ------------------------------------------------------------ stages
    @handles("acquire")
    def _on_acquire(self, arm: str, out: dict[str, Any]) -> None:
        # each new recording is an MCAP file of its own in the store: log where, and what, not every sample again
        self._json("/acquire", {"paths": out.get("paths", []),
                                "recordings": [{"name": r.name, "teacher": r.teacher, "meta": r.meta,
                                                "arms": {a: len(st) for a, st in r.arms.items()}}
                                               for r in out["recordings"]]})

    @handles("load")
    def _on_load(self, arm: str, out: dict[str, Any]) -> None:
        self._recordings("/recordings", out["recordings"])

    @handles("learn")
    def _on_learn(self, arm: str, out: dict[str, Any]) -> None:
        # each arm's distances, selection, GMM and GMR are logged by their own steps; here the outcome per arm
        self._json("/learn", {a: {"reference": r.recording_of(r.selection.reference), "n_components":
                                  r.model.n_components, "rmse_position_m": r.rmse_position_m,
                                  "rmse_orientation_deg": r.rmse_orientation_deg} for a, r in out["results"].items()})

    @handles("figures")
    def _on_figures(self, arm: str, out: dict[str, Any]) -> None:
        self._json("/figures", {"files": out["files"]})

    @handles("distances")
    def _on_distances(self, arm: str, out: dict[str, Any]) -> None:
        d = np.asarray(out["distances"])
        self._json(f"/{arm}/distances", {"dims": POSE_DIMS[: d.shape[2]], "distances": d, "summed": d.sum(axis=2)})

    @handles("select")
    def _on_select(self, arm: str, out: dict[str, Any]) -> None:
        sel, ids = out["selection"], tuple(out.get("recording_ids", ()))
        rec = (lambda i: ids[i]) if ids else (lambda i: i)
        self._json(f"/{arm}/selection", {
            "reference": sel.reference, "partners": sel.partners, "similarity": sel.similarity, "dims": sel.dims,
            "recording_ids": ids, "reference_recording": rec(sel.reference),
            "partner_recordings": [rec(p) for p in sel.partners]})
        self._json(f"/{arm}/aligned", {"t": sel.t, "path": sel.path, "aligned": sel.aligned})
        duration = 0.0
        for k, demo in enumerate(sel.aligned):
            role = "reference" if k == 0 else f"partner_{k}"
            duration = max(duration, self._series(f"/{arm}/aligned/{role}", sel.t, demo))
        self._advance(duration)

    @handles("gmm")
    def _on_gmm(self, arm: str, out: dict[str, Any]) -> None:
        model = out["model"]
        self._json(f"/{arm}/gmm", {"priors": model.priors, "means": model.means, "covariances": model.covariances,
                                   "log_likelihood": out.get("log_likelihood")})
        first = model.means.shape[1] - 7  # the pose is the last 7 columns (after t)
        if first < 0:
            return
        ents = []
        for k in range(model.n_components):
            vals, vecs = np.linalg.eigh(model.covariances[k, first:first + 3, first:first + 3])
            if np.linalg.det(vecs) < 0:  # a rotation, not a reflection
                vecs[:, 0] = -vecs[:, 0]
            pose = np.concatenate([model.means[k, first:first + 3], quaternion.from_matrix(vecs)])
            size = 2 * N_STD * np.sqrt(np.clip(vals, 0, None))
            ents.append(foxglove.entity(self._now(), f"{arm}/gmm/{k}", spheres=[foxglove.shape(pose, size, _color(arm, 0.3))]))
        self._writer.write(f"/{arm}/gmm/ellipsoids", "foxglove.SceneUpdate", self._now(), foxglove.scene_update(ents))

    @handles("gmr")
    def _on_gmr(self, arm: str, out: dict[str, Any]) -> None:
        traj = out["trajectory"]
        self._json(f"/{arm}/gmr", {"t": traj.t, "pose": traj.pose, "covariance": traj.covariance})
        picks = np.unique(np.linspace(0, len(traj.t) - 1, min(40, len(traj.t))).astype(int))
        tube = [foxglove.shape(traj.pose[i], 2 * N_STD * np.sqrt(np.clip(np.diag(traj.covariance[i])[:3], 0, None)),
                             _color(arm, 0.2)) for i in picks]
        ent = foxglove.entity(self._now(), f"{arm}/gmr", spheres=tube,
                            lines=[foxglove.line_strip(traj.pose[:, :3], _color(arm))])
        self._writer.write(f"/{arm}/gmr/covariance", "foxglove.SceneUpdate", self._now(), foxglove.scene_update([ent]))
        self._advance(self._series(f"/{arm}/gmr", traj.t, traj.pose))

    @handles("segment")
    def _on_segment(self, arm: str, out: dict[str, Any]) -> None:
        seg = out["segmentation"]
        self._json("/segmentation", {"objects": [vars(o) for o in seg.objects], "actions": [vars(a) for a in seg.actions],
                                     "labels": seg.labels, "arm_order": seg.arm_order,
                                     "action_points": {a: [p.to_json() for p in points]
                                                       for a, points in seg.action_points.items()}})
        self._cubes("/segmentation/objects", seg.objects)

    @handles("store")
    def _on_store(self, arm: str, out: dict[str, Any]) -> None:
        task = out["task"]
        self._json("/library", {"task": task.name, "version": out.get("version", task.version),
                                "path": out.get("path"), "objects": [o.name for o in task.objects],
                                "actions": [vars(a) for a in task.actions], "labels": task.labels,
                                "provenance": task.provenance})

    @handles("perceive")
    def _on_perceive(self, arm: str, out: dict[str, Any]) -> None:
        scene = tuple(out["scene"])
        self._json("/scene", [vars(o) for o in scene])
        self._cubes("/scene/objects", scene)

    @handles("match")
    def _on_match(self, arm: str, out: dict[str, Any]) -> None:
        self._json("/match", {"task": out["task"].name, "version": out.get("version"), "score": out.get("score"),
                              "candidates": out.get("candidates", [])})

    @handles("confirm")
    def _on_confirm(self, arm: str, out: dict[str, Any]) -> None:
        self._json("/confirm", {"decision": out.get("decision")})

    @handles("preview")
    def _on_preview(self, arm: str, out: dict[str, Any], stage: str = "preview") -> None:
        rep = out["report"]
        self._json(f"/{stage}/report", {"success": rep.success, "checks": rep.checks, "failed": rep.failed,
                                        "details": rep.details})
        tracks = {**rep.object_tracks, **rep.arm_tracks}
        n = min((len(v) for v in tracks.values()), default=0)
        ft = np.arange(n) / 30.0 if rep.frame_times is None else np.asarray(rep.frame_times, float)[:n]
        rel = ft - ft[0] if n else ft
        for f in range(n):
            ents = [foxglove.entity(self._now(rel[f]), f"object/{name}", cubes=[foxglove.shape(
                track[f], self._sizes.get(name, DEFAULT_SIZE), _OBJECT_COLOR)]) for name, track in rep.object_tracks.items()]
            ents += [foxglove.entity(self._now(rel[f]), f"arm/{name}", arrows=[{
                "pose": foxglove.pose_msg(track[f]), "shaft_length": 0.06, "shaft_diameter": 0.01, "head_length": 0.03,
                "head_diameter": 0.025, "color": _color(name)}]) for name, track in rep.arm_tracks.items()]
            self._writer.write(f"/{stage}/scene", "foxglove.SceneUpdate", self._now(rel[f]), foxglove.scene_update(ents))
        for name, track in rep.arm_tracks.items():
            self._series(f"/{stage}/{name}", ft, np.asarray(track)[:n])
            for f in range(n):  # the end effector as a frame, for Foxglove's transform tree
                self._writer.write(f"/{stage}/tf", "foxglove.FrameTransform", self._now(rel[f]),
                                   foxglove.frame_transform(self._now(rel[f]), track[f], f"{name}_ee"))
        self._advance(float(rel[-1]) if n else 0.0)

    @handles("execute")
    def _on_execute(self, arm: str, out: dict[str, Any]) -> None:
        self._on_preview(arm, out, stage="execute")
