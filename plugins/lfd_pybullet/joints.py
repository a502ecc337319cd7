"""Replaying joint trajectories in the simulated cell, as a joint_trajectory_controller would play them.

An exported task (``stage=export export.format=ros2``) carries per arm a joint
trajectory and gripper commands. :func:`replay` drives the arms through them at the
controller rate (joint targets interpolated linearly between the trajectory's points,
the vacuum switched where the commands switch), one arm after the other as the
times say, and then checks the task's success with the executor's own checks.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.online.matching import assign
from lfd.online.placements import placements
from lfd.online.reproduction import reproduce
from lfd.types import ExecutionReport, ObjectObservation, Task
from lfd_pybullet.outcome import task_outcome

__all__ = ["replay"]


def _targets(plan: dict[str, Any], times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t, q = np.asarray(plan["t"], float), np.asarray(plan["q"], float)
    joints = np.stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])], axis=1)
    idx = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 1)
    return joints, np.asarray(plan["gripper"], bool)[idx]


def replay(
    executor: Any, world: Any, task: Task, scene: Sequence[ObjectObservation], plans: dict[str, dict[str, Any]]
) -> ExecutionReport:
    """Play ``plans`` (per arm ``t`` (k,), ``q`` (k, n), ``gripper`` (k,)) on ``scene``; check ``task``'s success."""
    world.reset(objects=list(scene))
    placed = world.objects()
    assignment = assign(task, placed, executor.size_tolerance_m)
    rep = reproduce(task, assignment, adapt=executor.adapt, hold_fraction=executor.hold_fraction)
    start = world.object_poses()
    dt = executor.physics_substeps * world.timestep
    end = max(float(np.asarray(p["t"])[-1]) for p in plans.values())
    releases: dict[str, list[str | None]] = {arm: [] for arm in plans}
    lost: list[str] = []
    state = {arm: False for arm in plans}
    holding: dict[str, str | None] = {arm: None for arm in plans}
    ticks = np.arange(0.0, end + dt / 2, dt)
    commands = {arm: _targets(plan, ticks) for arm, plan in plans.items()}
    for k in range(len(ticks)):
        for arm, (q, grip) in commands.items():
            world.set_joint_targets(arm, q[k])
            if bool(grip[k]) != state[arm]:
                if not grip[k]:
                    releases[arm].append(world.held(arm))
                world.set_gripper(arm, bool(grip[k]))
                state[arm] = bool(grip[k])
        world.step(executor.physics_substeps)
        for arm in plans:
            now = world.held(arm)
            if state[arm] and holding[arm] is not None and now is None:
                lost.append(holding[arm])  # type: ignore[arg-type]
            holding[arm] = now if state[arm] else None
    for _ in range(int(round(executor.settle_s / dt))):
        world.step(executor.physics_substeps)
    held_at_release: dict[int, str | None] = {}
    for arm in plans:  # the k-th opening of an arm is its k-th placement's release
        for p, held in zip([p for p in placements(task) if p.arm == arm], releases[arm]):
            held_at_release[p.release] = held
    checks, details = task_outcome(
        world, task, rep, assignment, start, held_at_release, lost, executor.clearance_m, executor.table_height
    )
    details.update({"replayed": "joint trajectories", "sim_time_s": float(world.time), "robot": world.robot.name})
    return ExecutionReport(success=all(checks.values()), checks=checks, details=details)
