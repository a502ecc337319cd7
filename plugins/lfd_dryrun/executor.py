"""Executor ``dryrun``: everything but moving.

It builds the reproduction that an executor would play (adapted to the
perceived objects, or plain replay with ``adapt=False``), then predicts the
outcome kinematically, assuming a rigid grasp:

- ``<arm>_grasps_<object>``: at the grasp point the gripper is within
  ``grasp_tolerance_m`` of the perceived object's box (on or in it);
- ``<object>_<relation>_<place object>`` (e.g. ``A_on_C``, ``B_next_to_C``):
  the object, carried rigidly from the grasp to the release point and then
  dropped straight down onto the table or the box beneath it, stands in
  the demonstrated relation to the place object (:func:`lfd.geometry.relation`)
  and within ``place_tolerance_m`` of its demonstrated placement; it needs a
  successful grasp;
- ``<arm>_retreated``: the arm's last pose keeps ``clearance_m`` from every object;
- ``<arm>_within_workspace``: the reproduction strays at most ``max_shift_m``
  from the learned trajectory (where the arm is known to reach);
- ``<arm>_speed_ok``: no sample-to-sample speed above ``max_speed_m_s``;
- ``within_step_limits``: no step of the reproduction between two of its samples beyond the
  demonstrations' fastest over that interval, with a margin (:mod:`lfd.online.step_limits`);
- ``no_collision``: the tool, its wrist and a carried box stay clear of every
  obstacle (``scene.obstacles``; geometry only, the dry run has no arm model).
  ``details["collisions"]``: per arm, the first contact with each obstacle it reaches,
  ``{"t": s on the tracks' timeline, "obstacle": name, "with": the held box, or "tool"}``.

With obstacles and ``avoid``, the reproduction is first bent around them
(:func:`lfd.online.detour.detour`, keeping ``clearance_m``).

The arms act one after the other, in the task's order. ``preview`` and
``execute`` give the same prediction (a dry run has nothing to execute), with
end-effector and object tracks at ``fps`` for the run log; no frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd import geometry as geo
from lfd.online.detour import avoidance_record, detour, infeasible_report, path_clearance
from lfd.online.executor_base import ReproducingExecutor
from lfd.online.placements import placements
from lfd.online.step_limits import CHECK as STEP_CHECK
from lfd.online.step_limits import within_step_limits
from lfd.params import Interval
from lfd.stages import Progress
from lfd.types import ExecutionReport, ObjectObservation, Reproduction, Task


class DryRunExecutor(ReproducingExecutor):
    """Predict a task's outcome on a scene without moving anything (see module docstring)."""

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **ReproducingExecutor._parameter_constraints,  # adapt, ..., max_deviation_m: the options every executor has
        "grasp_tolerance_m": [Interval(float, 0.0, None, closed="neither")],
        "place_tolerance_m": [Interval(float, 0.0, None, closed="neither")],
        "max_shift_m": [Interval(float, 0.0, None, closed="neither")],
        "max_speed_m_s": [Interval(float, 0.0, None, closed="neither")],
    }

    def __init__(
        self,
        adapt: bool = True,
        pin_action_points: bool = True,
        hold_fraction: float = 0.3,
        size_tolerance_m: float = 0.01,
        grasp_tolerance_m: float = 0.01,
        place_tolerance_m: float = 0.02,
        clearance_m: float = 0.05,
        max_shift_m: float = 0.25,
        max_speed_m_s: float = 1.5,
        fps: float = 10.0,
        avoid: bool = True,
        max_deviation_m: float = 0.3,
    ) -> None:
        self.adapt = adapt
        self.pin_action_points = pin_action_points
        self.hold_fraction = hold_fraction
        self.size_tolerance_m = size_tolerance_m
        self.grasp_tolerance_m = grasp_tolerance_m
        self.place_tolerance_m = place_tolerance_m
        self.clearance_m = clearance_m
        self.max_shift_m = max_shift_m
        self.max_speed_m_s = max_speed_m_s
        self.fps = fps
        self.avoid = avoid
        self.max_deviation_m = max_deviation_m

    def preview(
        self,
        task: Task,
        scene: Sequence[ObjectObservation],
        progress: Progress = None,
        obstacles: Sequence[ObjectObservation] = (),
    ) -> ExecutionReport:
        """Predict the outcome of ``task`` on ``scene`` (with ``obstacles``); too quick to report ``progress``."""
        return self._predict(task, scene, tuple(obstacles))

    def execute(
        self,
        task: Task,
        scene: Sequence[ObjectObservation],
        progress: Progress = None,
        obstacles: Sequence[ObjectObservation] = (),
    ) -> ExecutionReport:
        """The same prediction: a dry run moves nothing."""
        return self._predict(task, scene, tuple(obstacles))

    # ------------------------------------------------------------------
    def _predict(
        self, task: Task, scene: Sequence[ObjectObservation], obstacles: tuple[ObjectObservation, ...] = ()
    ) -> ExecutionReport:
        self.validate_params()
        assignment, rep = self.reproduce_on(task, scene, obstacles)
        avoidance: dict[str, Any] = {}
        if obstacles and self.avoid:
            learned = rep
            rep, done = detour(task, rep, obstacles, self.clearance_m, max_deviation_m=self.max_deviation_m)
            avoidance = avoidance_record(learned, done)
            if not all(a.feasible for a in done.values()):
                return infeasible_report(avoidance, assignment)
        checks: dict[str, bool] = {}
        details: dict[str, float | str | bool | dict] = {
            "adapted": self.adapt,
            "pinned": self.adapt and self.pin_action_points,
            "assignment": {k: v.name for k, v in assignment.items()},
        }
        final = {o.name: o for o in scene}  # where every perceived object ends up
        table_z = min(float(o.pose[2] - o.size[2] / 2) for o in scene)  # the boxes stand on the table
        moves = []  # (arm, grasp, release, object name, pose in gripper frame) for the tracks
        for p in placements(task):
            pose = rep.pose[p.arm]
            picked, base = assignment[p.pick], final.get(assignment[p.place].name, assignment[p.place])
            grasp_gap = float(geo.point_box_distance(pose[p.grasp, :3], picked))
            grasped = grasp_gap <= self.grasp_tolerance_m
            checks[f"{p.arm}_grasps_{picked.name}"] = grasped
            held = geo.relative(pose[p.grasp], picked.pose)
            end = _settle(
                ObjectObservation(picked.name, geo.compose(pose[p.release], held), picked.size),
                [o for n, o in final.items() if n != picked.name],
                table_z,
            )
            place_error = float(np.linalg.norm(geo.relative(geo.flat_pose(base.pose), end.pose)[:3] - p.offset[:3]))
            checks[f"{picked.name}_{p.relation}_{base.name}"] = bool(
                grasped and geo.relation(end, base) == p.relation and place_error <= self.place_tolerance_m
            )
            details[f"{p.arm}_grasp_gap_m"] = grasp_gap
            details[f"{picked.name}_place_error_m"] = place_error
            if grasped:
                final[picked.name] = end
                moves.append((p.arm, p.grasp, p.release, picked.name, held))
        for arm in rep.arm_order:
            pose = rep.pose[arm]
            last = pose[-1, :3]
            gap = min(float(geo.point_box_distance(last, o)) for o in final.values()) if final else np.inf
            checks[f"{arm}_retreated"] = bool(gap >= self.clearance_m)
            shift = float(np.linalg.norm(pose[:, :3] - task.arms[arm].trajectory.pose[:, :3], axis=1).max())
            checks[f"{arm}_within_workspace"] = shift <= self.max_shift_m
            dt = np.diff(rep.t[arm])
            speed = (
                float((np.linalg.norm(np.diff(pose[:, :3], axis=0), axis=1) / np.maximum(dt, 1e-9)).max())
                if len(dt)
                else 0.0
            )
            checks[f"{arm}_speed_ok"] = speed <= self.max_speed_m_s
            details.update({f"{arm}_clearance_m": gap, f"{arm}_max_shift_m": shift, f"{arm}_max_speed_m_s": speed})
        gaps = {}
        for arm in rep.arm_order:
            lo, hi = rep.window[arm]
            gaps[arm] = float(path_clearance(task, rep, arm, obstacles)[lo:hi].min()) if obstacles else float("inf")
        checks["no_collision"] = all(g > 0.0 for g in gaps.values())
        checks[STEP_CHECK], details["step_limits"] = within_step_limits(task, rep)
        if obstacles:
            details["obstacle_clearance_m"] = gaps
            details["collisions"] = _contacts(task, rep, obstacles, moves)
        if avoidance:
            details["avoidance"] = avoidance
        times, arm_tracks, object_tracks = self._tracks(rep, scene, moves)
        return ExecutionReport(
            success=all(checks.values()),
            checks=checks,
            details=details,
            arm_tracks=arm_tracks,
            object_tracks=object_tracks,
            frame_times=times,
            planned_paths={arm: np.asarray(rep.pose[arm], float) for arm in rep.arm_order},
        )

    def _tracks(self, rep: Reproduction, scene: Sequence[ObjectObservation], moves: list) -> tuple:
        """End-effector and object poses at ``fps`` over the arms' sequential timeline (active windows)."""
        starts, offset = _timeline(rep)
        times = np.arange(0.0, offset + 1e-9, 1.0 / self.fps)
        arm_tracks, index = {}, {}
        for arm in rep.arm_order:
            lo, hi = rep.window[arm]
            idx = np.searchsorted(rep.t[arm], times - starts[arm])
            index[arm] = np.clip(idx, lo, hi - 1)
            arm_tracks[arm] = rep.pose[arm][index[arm]]
        object_tracks = {o.name: np.tile(o.pose, (len(times), 1)) for o in scene}
        for arm, grasp, release, name, held in moves:
            for f in np.flatnonzero(index[arm] >= grasp):
                object_tracks[name][f] = geo.compose(rep.pose[arm][min(int(index[arm][f]), release)], held)
        return times, arm_tracks, object_tracks


def _timeline(rep: Reproduction) -> tuple[dict[str, float], float]:
    """The arms one after the other: per arm, timeline time = arm time + ``starts[arm]``; the total duration."""
    starts, offset = {}, 0.0
    for arm in rep.arm_order:
        lo, hi = rep.window[arm]
        starts[arm] = offset - float(rep.t[arm][lo])
        offset += float(rep.t[arm][hi - 1] - rep.t[arm][lo])
    return starts, offset


def _contacts(
    task: Task, rep: Reproduction, obstacles: Sequence[ObjectObservation], moves: list
) -> dict[str, list[dict[str, Any]]]:
    """Per arm, its first contact with each obstacle it reaches, in time order (see the module docstring)."""
    starts, _ = _timeline(rep)
    found: dict[str, list[dict[str, Any]]] = {}
    for arm in rep.arm_order:
        lo, hi = rep.window[arm]
        for obstacle in obstacles:
            inside = np.flatnonzero(path_clearance(task, rep, arm, [obstacle])[lo:hi] <= 0.0)
            if len(inside):
                i = lo + int(inside[0])
                held = next((name for a, g, r, name, _ in moves if a == arm and g <= i < r), "tool")
                t = round(float(rep.t[arm][i]) + starts[arm], 3)
                found.setdefault(arm, []).append({"t": t, "obstacle": obstacle.name, "with": held})
        found.get(arm, []).sort(key=lambda c: c["t"])
    return found


def _settle(
    obj: ObjectObservation, others: list[ObjectObservation], table_z: float, tolerance_m: float = 0.015
) -> ObjectObservation:
    """A released upright box falls straight down onto the table or the highest box beneath it.

    A box released more than ``tolerance_m`` below that surface (pushed into it) is left where it is.
    """
    bottom = float(obj.pose[2] - obj.size[2] / 2)
    rest = table_z
    for other in others:
        top = float(other.pose[2] + other.size[2] / 2)
        if top <= bottom + tolerance_m and geo.footprint_gap(obj, other) == 0.0:
            rest = max(rest, top)
    if bottom < rest - tolerance_m:
        return obj
    pose = obj.pose.copy()
    pose[2] = rest + obj.size[2] / 2
    return ObjectObservation(obj.name, pose, obj.size)
