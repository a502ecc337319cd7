"""The success checks of a run on the simulated cell, on its outcome (see :mod:`lfd_pybullet.executor`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import geometry as geo
from lfd import quaternion as quat
from lfd.online.placements import placements
from lfd.types import Reproduction, Task

__all__ = ["IN_PLACE_M", "UPRIGHT_DEG", "task_outcome"]

IN_PLACE_M = 0.02
UPRIGHT_DEG = 15.0


def task_outcome(
    world: Any,
    task: Task,
    rep: Reproduction,
    assignment: dict,
    start: dict,
    held_at_release: dict,
    lost: list[str],
    clearance_m: float,
    table_height: float,
) -> tuple[dict[str, bool], dict[str, Any]]:
    """The checks (grasps, relations, boxes in place, retreats, nothing dropped) and their details."""
    final = {o.name: o for o in world.objects()}
    checks: dict[str, bool] = {}
    details: dict[str, Any] = {}
    picked = set()
    for p in placements(task):
        box, base = assignment[p.pick].name, assignment[p.place].name
        picked.add(box)
        checks[f"{p.arm}_grasps_{box}"] = held_at_release.get(p.release) == box
        rel = geo.relation(final[box], final[base])
        checks[f"{box}_{p.relation}_{base}"] = rel == p.relation
        err = geo.relative(geo.flat_pose(final[base].pose), final[box].pose)[:3] - p.offset[:3]
        details[f"{box}_relation"] = rel
        details[f"{box}_place_error_m"] = float(np.linalg.norm(err))
    for name in final:
        if name not in picked:
            shift = float(np.linalg.norm(final[name].pose[:2] - start[name][:2]))
            checks[f"{name}_in_place"] = shift < IN_PLACE_M
            details[f"{name}_shift_m"] = shift
    for arm in rep.arm_order:
        tip = world.ee_pose(arm)[:3]
        gap = min(float(geo.point_box_distance(tip, o)) for o in final.values())
        checks[f"{arm}_retreated"] = world.held(arm) is None and gap >= clearance_m
        details[f"{arm}_clearance_m"] = gap
    z = np.array([0.0, 0.0, 1.0])
    tilt = {n: float(np.degrees(np.arccos(np.clip(quat.rotate(o.pose[3:], z)[2], -1, 1)))) for n, o in final.items()}
    low = {n: float(o.pose[2] - o.size[2] / 2 - table_height) for n, o in final.items()}
    fallen = [n for n in final if tilt[n] > UPRIGHT_DEG or low[n] < -0.01]
    checks["nothing_dropped"] = not lost and not fallen
    details.update({"lost": sorted(set(lost)), "fallen": fallen, "tilt_deg": tilt})
    return checks, details
