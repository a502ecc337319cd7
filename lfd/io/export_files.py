"""A stored task version as plain files: per arm a CSV and an ``.npy`` of the learned trajectory, and a JSON.

``<task>_v<n>_<arm>.csv`` has the columns of :data:`COLUMNS`, each name ending in its unit:
``t_s`` (seconds), the pose ``x_m, y_m, z_m`` (metres) and ``qx, qy, qz, qw`` (a unit
quaternion, scalar last), ``gripper`` (1 while the gripper holds, from the action points),
and the GMR covariance of ``(x, y, z, qx, qy, qz, qw)``, row-major: ``cov_x_x_m2`` (m²),
``cov_x_qx_m`` (m), ``cov_qx_qy`` (no unit), ... (:data:`UNITS`). lfd's own CSV reader
(``source=files``) reads it back as a recording of one arm (``source.arm``), the units
taken from the names and the covariance columns ignored.
``<task>_v<n>_<arm>.npy`` is the same table as float64 (m, 58). ``<task>_v<n>.json``
names the columns and holds the actions, the action points, the objects and the
task's provenance. Everything is data: JSON, CSV and a plain ``.npy`` (no pickle).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.io.jsonable import dumps
from lfd.io.task_names import safe_task_name
from lfd.online.reproduction import gripper_command
from lfd.types import POSE_DIMS, Task

__all__ = ["COLUMNS", "UNITS", "stem", "file_part", "file_names", "trajectory_table", "task_json", "write_files"]

_DIMS = list(POSE_DIMS)
_UNIT = {"x": "m", "y": "m", "z": "m"}  # the quaternion's components have no unit


def _cov_name(a: str, b: str) -> str:
    """``cov_x_y_m2``, ``cov_x_qw_m``, ``cov_qx_qy``: the covariance entry's name with its unit."""
    unit = {2: "_m2", 1: "_m", 0: ""}[(a in _UNIT) + (b in _UNIT)]
    return f"cov_{a}_{b}{unit}"


#: the columns of the CSV and the npy table, each named with its unit
COLUMNS = [
    "t_s",
    *[f"{d}_{_UNIT[d]}" if d in _UNIT else d for d in _DIMS],
    "gripper",
    *[_cov_name(a, b) for a in _DIMS for b in _DIMS],
]
#: the unit of every column (``1``: a number without unit), written into the JSON beside the tables
UNITS = {c: "s" if c == "t_s" else "m" if c[-2:] == "_m" else "m^2" if c.endswith("_m2") else "1" for c in COLUMNS}


def stem(task: Task) -> str:
    """``<task>_v<n>``, the start of every exported file's name: one file-name component, never a path.

    A name stored before task names had a grammar (``../x``, ``my data``) is made safe here.
    """
    return f"{file_part(task.name)}_v{int(task.version)}"


def file_part(name: str) -> str:
    """``name`` (a task's or an arm's) as a safe part of a file name (:func:`lfd.io.task_names.safe_task_name`)."""
    return safe_task_name(str(name), "task")


def file_names(task: Task) -> list[str]:
    """The names of the files :func:`write_files` writes for ``task``."""
    per_arm = [f"{stem(task)}_{file_part(arm)}{ext}" for arm in task.arms for ext in (".csv", ".npy")]
    return [*per_arm, f"{stem(task)}.json"]


def trajectory_table(task: Task, arm: str) -> np.ndarray:
    """The arm's learned trajectory as the table of :data:`COLUMNS`, shape (m, 58)."""
    traj = task.arms[arm].trajectory
    grip = gripper_command(task, arm).astype(float)
    return np.column_stack([traj.t, traj.pose, grip, traj.covariance.reshape(len(traj.t), -1)])


def task_json(task: Task) -> dict[str, Any]:
    """What the tables do not hold: actions, action points, objects, provenance (JSON data)."""
    return {
        "task": task.name,
        "version": task.version,
        "columns": COLUMNS,
        "units": UNITS,
        "arms": list(task.arms),
        "actions": [vars(a) for a in task.actions],
        "action_points": {arm: [p.to_json() for p in points] for arm, points in task.action_points.items()},
        "labels": dict(task.labels),
        "objects": [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in task.objects],
        "provenance": task.provenance,
    }


def write_files(task: Task, folder: Path) -> list[Path]:
    """Write the CSV, npy and JSON files of ``task`` into ``folder``; return their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    names = iter(file_names(task))
    for arm in task.arms:
        table = trajectory_table(task, arm)
        csv = folder / next(names)
        np.savetxt(csv, table, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.10g")
        npy = folder / next(names)
        np.save(npy, table, allow_pickle=False)
        out += [csv, npy]
    meta = folder / next(names)
    meta.write_text(dumps(task_json(task), indent=2))
    return [*out, meta]
