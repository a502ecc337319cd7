"""Every arm of a :class:`~lfd.types.Reproduction` kept clear of the obstacles (:func:`lfd.online.avoidance.avoid`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from lfd.online.avoidance import Avoidance, Extra, avoid, clearance
from lfd.online.placements import placements
from lfd.types import ExecutionReport, ObjectObservation, Reproduction, Task

__all__ = ["carried_sizes", "action_samples", "detour", "path_clearance", "avoidance_record", "infeasible_report"]


def carried_sizes(task: Task, rep: Reproduction, arm: str) -> np.ndarray:
    """Size (m, 3) of the box ``arm`` holds at each sample of the reproduction (zeros when it holds none)."""
    m = len(rep.t[arm])
    sizes = np.zeros((m, 3))
    for p in placements(task):
        if p.arm == arm and p.pick in rep.assignment:
            sizes[p.grasp : p.release] = rep.assignment[p.pick].size
    return sizes


def action_samples(rep: Reproduction, arm: str) -> np.ndarray:
    """The samples where ``arm``'s gripper switches (its action points), (m,) bool."""
    g = np.asarray(rep.gripper[arm], bool)
    fixed = np.zeros(len(g), bool)
    fixed[1:] |= g[1:] != g[:-1]
    fixed[:-1] |= g[1:] != g[:-1]
    return fixed


def path_clearance(task: Task, rep: Reproduction, arm: str, obstacles: Sequence[ObjectObservation]) -> np.ndarray:
    """Signed distance (m,) of the arm's tool and carried box to the nearest obstacle, per sample."""
    return clearance(rep.pose[arm], carried_sizes(task, rep, arm), obstacles)[0]


def detour(
    task: Task,
    rep: Reproduction,
    obstacles: Sequence[ObjectObservation],
    clearance_m: float,
    extra: Callable[[str], Extra | None] | None = None,
    **options: float,
) -> tuple[Reproduction, dict[str, Avoidance]]:
    """The reproduction with each arm's path deformed around ``obstacles``; and what was done per arm.

    ``extra(arm)``, if given, returns that arm's additional distances (an executor's link model).
    """
    poses, done = dict(rep.pose), {}
    for arm in rep.arm_order:
        lo, hi = rep.window[arm]
        fixed = action_samples(rep, arm)
        fixed[: lo + 1] = True  # the waiting before and after the active window stays at home
        fixed[hi - 1 :] = True
        result = avoid(
            rep.pose[arm],
            rep.t[arm],
            fixed,
            obstacles,
            clearance_m,
            carried=carried_sizes(task, rep, arm),
            extra=None if extra is None else extra(arm),
            **options,  # type: ignore[arg-type]
        )
        poses[arm], done[arm] = result.pose, result
    return dataclasses.replace(rep, pose=poses), done


def avoidance_record(learned: Reproduction, done: dict[str, Avoidance]) -> dict[str, dict[str, Any]]:
    """What :func:`detour` did per arm, as JSON data (an executor report's ``details["avoidance"]``).

    ``learned_path`` and ``path`` (the positions before and after) are there for a bent arm only.
    """
    return {
        arm: {
            "feasible": a.feasible,
            "why": a.why,
            "min_clearance_m": a.min_clearance_m,
            "max_deviation_m": a.max_deviation_m,
            "iterations": a.iterations,
            "learned_path": learned.pose[arm][:, :3].tolist() if a.moved else None,
            "path": a.pose[:, :3].tolist() if a.moved else None,
        }
        for arm, a in done.items()
    }


def infeasible_report(
    record: dict[str, dict[str, Any]], assignment: Mapping[str, ObjectObservation]
) -> ExecutionReport:
    """The report of a run stopped before anything moved: no collision-free path within the limits."""
    why = "; ".join(f"{arm} arm: {a['why']}" for arm, a in record.items() if not a["feasible"])
    return ExecutionReport(
        success=False,
        checks={"no_collision": False},
        details={"avoidance": record, "infeasible": why, "assignment": {k: v.name for k, v in assignment.items()}},
    )
