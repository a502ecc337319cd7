"""Around the obstacles on the simulated cell: the elastic band, OMPL joint plans, or the band then OMPL.

``executor.planner``:

- ``band``: the tool path bent around the obstacles (:func:`lfd.online.detour.detour`), the
  arm's links checked by pybullet's closest points after inverse kinematics;
- ``ompl``: every arm planned in joint space where its learned path comes too close
  (:func:`lfd_pybullet.planner.plan_arm`);
- ``auto`` (the default): the band first, OMPL for each arm where the band fails. Without the
  ``ompl`` package, ``auto`` stays with the band and says so in the arm's ``why``.

Per arm, ``details["avoidance"][arm]`` gains ``planner`` (what was used), ``planning_s`` and
``max_tilt_deg`` (the held box's largest tilt from its grasp), beside ``feasible``, ``why``,
``min_clearance_m`` and ``max_deviation_m``; ``planned_parts`` lists the planned times.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from lfd.online.detour import avoidance_record, detour
from lfd.types import ObjectObservation, Reproduction, Task
from lfd_pybullet.obstacles import link_shortfall

__all__ = ["PLANNERS", "avoid_obstacles"]

PLANNERS = ("band", "ompl", "auto")
_NO_OMPL = "; OMPL could plan it, but the 'ompl' package is not installed (pip install \"lfd[plan]\")"


def _band(ex: Any, world: Any, task: Task, rep: Reproduction, obstacles: tuple[ObjectObservation, ...]) -> Any:
    def links(arm: str) -> Any:
        return link_shortfall(world, arm, rep.pose[arm][:, 3:], ex.clearance_m)

    bent, done = detour(
        task, rep, obstacles, ex.clearance_m, extra=links, max_deviation_m=ex.max_deviation_m, max_iter=100
    )
    record = avoidance_record(rep, done)
    for a in record.values():
        a.update(planner="band", planning_s=0.0, max_tilt_deg=0.0, planned_parts=[])
    return bent, record


def avoid_obstacles(
    ex: Any, world: Any, task: Task, rep: Reproduction, obstacles: tuple[ObjectObservation, ...]
) -> tuple[Reproduction, dict[str, dict[str, Any]], dict[str, np.ndarray]]:
    """The reproduction kept clear of ``obstacles`` by ``ex.planner``; the record per arm; the joint plans per arm.

    ``ex`` is the pybullet executor (its ``clearance_m``, ``max_deviation_m``, ``planner``,
    ``planning_time_s``, ``max_tilt_deg``); the world's obstacles and boxes are placed.
    """
    from lfd_pybullet import ompl_bridge

    record: dict[str, dict[str, Any]] = {}
    out, placed = rep, list(world.objects())  # the checks move the arms and the held boxes: put back after each
    if ex.planner != "ompl":
        out, record = _band(ex, world, task, rep, obstacles)
        world.reset(objects=placed)
    want = [arm for arm in rep.arm_order if ex.planner == "ompl" or not record[arm]["feasible"]]
    if not want or ex.planner == "band":
        return out, record, {}
    if ex.planner == "auto" and not ompl_bridge.available():
        for arm in want:
            record[arm]["why"] += _NO_OMPL
        return out, record, {}
    ompl_bridge.load(f"executor.planner={ex.planner}")
    from lfd_pybullet.planner import plan_arm

    plans, poses, times = {}, dict(out.pose), dict(out.t)
    for arm in want:
        limits = ex.joint_limits(arm)
        opts = {
            "clearance_m": ex.clearance_m,
            "max_deviation_m": ex.max_deviation_m,
            "max_tilt_deg": ex.max_tilt_deg,
            "planning_time_s": ex.planning_time_s,
            "velocity": np.asarray(limits["velocity"], float),
            "acceleration": np.asarray(limits["acceleration"], float),
            "obstacles": obstacles,
        }
        plan = plan_arm(world, task, rep, arm, opts)
        world.reset(objects=placed)
        band_why = record.get(arm, {}).get("why", "")
        moved = bool(plan.parts)
        record[arm] = {
            "feasible": plan.feasible,
            "why": plan.why,
            "band_why": band_why,
            "min_clearance_m": plan.min_clearance_m,
            "max_deviation_m": plan.max_deviation_m,
            "iterations": 0,
            "planner": "ompl",
            "planning_s": plan.planning_s,
            "max_tilt_deg": plan.max_tilt_deg,
            "planned_parts": [[float(plan.t[a]), float(plan.t[b])] for a, b in plan.parts],
            "learned_path": rep.pose[arm][:, :3].tolist() if moved else None,
            "path": plan.pose[:, :3].tolist() if moved else None,
        }
        if plan.feasible:
            plans[arm], poses[arm], times[arm] = plan.q, plan.pose, plan.t
    return dataclasses.replace(out, pose=poses, t=times), record, plans
