"""A stored task version as a ROS 2 bag (MCAP storage, ``ros2`` profile): what ``ros2 bag play`` feeds a robot.

The bag is a folder ``<task>_v<n>/`` with ``<task>_v<n>_0.mcap`` and the ``metadata.yaml``
that rosbag2 writes, holding per arm:

- ``/<arm>/path`` (``nav_msgs/msg/Path``): the learned Cartesian path, in ``frame``;
- ``/<arm>_arm_controller/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``):
  one message with the arm's whole program (:mod:`lfd.io.joint_program`: it holds its start
  configuration until its turn, approaches the previewed plan, plays it), as a ros2_control
  joint_trajectory_controller takes it: ``header.stamp`` zero ("start when received"), the
  first point one step (``1 / rate_hz``) after the start, at the start configuration or on the
  approach, ``time_from_start`` strictly increasing, positions and velocities (central
  differences of the program) for every joint, no accelerations;
- ``/<arm>/gripper`` (``std_msgs/msg/Bool``): the gripper state at the start, then each
  switch at its time on the program's clock.

The messages are written with mcap-ros2-support (the ``ros`` extra), with their ROS 2
message definitions in the file, so that any ROS 2 reader decodes them.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import StageUnavailableError
from lfd.io.export_files import stem
from lfd.io.joint_program import ArmProgram, JointLimitError, JointLimits, check_limits, thin
from lfd.types import Task

__all__ = ["DEFINITIONS", "bag_name", "trajectory_points", "write_bag"]

_SEP = "=" * 80
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
_DURATION = "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec"
_HEADER = f"MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n{_SEP}\n{_TIME}"
_POSE = "\n".join(
    [
        "MSG: geometry_msgs/PoseStamped",
        "std_msgs/Header header",
        "Pose pose",
        _SEP,
        "MSG: geometry_msgs/Pose",
        "Point position",
        "Quaternion orientation",
        _SEP,
        "MSG: geometry_msgs/Point",
        "float64 x\nfloat64 y\nfloat64 z",
        _SEP,
        "MSG: geometry_msgs/Quaternion",
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    ]
)
#: the ROS 2 message definitions written into the bag (the type's own fields, then its dependencies)
DEFINITIONS = {
    "nav_msgs/msg/Path": "\n".join(
        ["std_msgs/Header header", "geometry_msgs/PoseStamped[] poses", _SEP, _HEADER, _SEP, _POSE]
    ),
    "trajectory_msgs/msg/JointTrajectory": "\n".join(
        [
            "std_msgs/Header header",
            "string[] joint_names",
            "JointTrajectoryPoint[] points",
            _SEP,
            _HEADER,
            _SEP,
            "MSG: trajectory_msgs/JointTrajectoryPoint",
            "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort",
            "builtin_interfaces/Duration time_from_start",
            _SEP,
            _DURATION,
        ]
    ),
    "std_msgs/msg/Bool": "bool data",
}


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": int(ns) // 10**9, "nanosec": int(ns) % 10**9}


def _pose(ns: int, frame: str, p: np.ndarray) -> dict[str, Any]:
    return {
        "header": {"stamp": _stamp(ns), "frame_id": frame},
        "pose": {
            "position": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])},
            "orientation": {"x": float(p[3]), "y": float(p[4]), "z": float(p[5]), "w": float(p[6])},
        },
    }


def bag_name(task: Task) -> str:
    """The name of the bag folder :func:`write_bag` writes for ``task``: ``<task>_v<n>``."""
    return stem(task)


def trajectory_points(program: ArmProgram, rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points of ``program`` that the bag's JointTrajectory holds: ``t`` (k,) s, positions and velocities (k, n).

    About ``rate_hz`` a second, and every point where the gripper switches, the arm's turn
    begins and the approach ends; never the start itself (t = 0).
    """
    t, q = program.t, program.q
    marks = [int(np.searchsorted(t, program.turn)), int(np.searchsorted(t, program.reached))]
    switches = np.flatnonzero(program.gripper[1:] != program.gripper[:-1]) + 1
    keep = thin(t, rate_hz, np.r_[marks, switches])
    keep = keep[keep > 0]
    v = np.zeros_like(q)
    v[1:-1] = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    return t[keep], q[keep], v[keep]


def write_bag(
    task: Task,
    folder: Path,
    programs: dict[str, ArmProgram],
    frame: str = "world",
    rate_hz: float = 25.0,
    limits: dict[str, JointLimits] | None = None,
) -> Path:
    """Write the bag folder of ``task`` (see the module docstring) under ``folder``; return the bag folder.

    Parameters
    ----------
    programs : dict of arm to ArmProgram
        Each arm's program (:func:`lfd.io.joint_program.build_program`).
    limits : dict of arm to JointLimits, optional
        Refuse (:class:`lfd.io.joint_program.JointLimitError`) a trajectory that leaves them, before
        anything is written: positions, and the finite-difference velocities and accelerations of the
        written points from the start configuration on.
    """
    try:
        from mcap_ros2.writer import Writer
    except ImportError as exc:
        raise StageUnavailableError(
            f"export.format=ros2 writes with mcap-ros2-support: expected it to be importable, received ImportError "
            f"({exc}). Install the ROS extra: pip install 'lfd[ros]'."
        ) from exc
    points = {arm: trajectory_points(p, rate_hz) for arm, p in programs.items()}
    for arm, (t, q, v) in points.items():
        if limits is not None:
            check_limits(
                "the ros2 export's joint trajectory",
                arm,
                programs[arm].names,
                np.r_[0.0, t],
                np.vstack([programs[arm].q[:1], q]),
                limits[arm],
            )
            _check_speeds(arm, programs[arm].names, t, v, limits[arm])
    name = bag_name(task)
    bag = folder / name
    bag.mkdir(parents=True, exist_ok=True)
    file = bag / f"{name}_0.mcap"
    t0 = time.time_ns()
    counts: dict[tuple[str, str], int] = {}
    last = t0
    zero = {"sec": 0, "nanosec": 0}  # "start when received": joint_trajectory_controller's own rule
    with open(file, "wb") as f:
        writer = Writer(f)
        schemas = {k: writer.register_msgdef(k, v) for k, v in DEFINITIONS.items()}

        def write(topic: str, type_: str, ns: int, message: dict) -> None:
            nonlocal last
            writer.write_message(topic, schemas[type_], message, log_time=ns, publish_time=ns)
            counts[(topic, type_)] = counts.get((topic, type_), 0) + 1
            last = max(last, ns)

        for arm, model in task.arms.items():
            traj = model.trajectory
            poses = [_pose(t0 + int(t * 1e9), frame, p) for t, p in zip(traj.t, traj.pose)]
            write(
                f"/{arm}/path",
                "nav_msgs/msg/Path",
                t0,
                {"header": {"stamp": _stamp(t0), "frame_id": frame}, "poses": poses},
            )
        for arm, program in programs.items():
            t, q, v = points[arm]
            message = {
                "header": {"stamp": zero, "frame_id": ""},
                "joint_names": list(program.names),
                "points": [
                    {
                        "positions": q[k].tolist(),
                        "velocities": v[k].tolist(),
                        "accelerations": [],
                        "effort": [],
                        "time_from_start": _stamp(int(round(t[k] * 1e9))),
                    }
                    for k in range(len(t))
                ],
            }
            write(f"/{arm}_arm_controller/joint_trajectory", "trajectory_msgs/msg/JointTrajectory", t0, message)
            grip = program.gripper
            for k in [0, *np.flatnonzero(grip[1:] != grip[:-1]) + 1]:
                ns = t0 + int(round(program.t[k] * 1e9))
                write(f"/{arm}/gripper", "std_msgs/msg/Bool", ns, {"data": bool(grip[k])})
        writer.finish()
    _metadata(bag, file, counts, t0, last)
    return bag


def _check_speeds(arm: str, names: list[str], t: np.ndarray, v: np.ndarray, limits: JointLimits) -> None:
    """The points' own velocity fields within the velocity limits."""
    over = np.abs(v) > limits.velocity + 1e-9
    if over.any():
        k, j = np.argwhere(over)[0]
        raise JointLimitError(
            f"the ros2 export's joint trajectory would move {names[j]} ({arm} arm) at {abs(v[k, j]):.3f} rad/s at "
            f"t = {t[k]:.3f} s, beyond the {limits.robot}'s velocity limit of {limits.velocity[j]:.3f} rad/s: "
            "expected every joint within the robot model's limits. Nothing was written."
        )


def _metadata(bag: Path, file: Path, counts: dict[tuple[str, str], int], t0: int, last: int) -> None:
    """``metadata.yaml`` as rosbag2 writes it (version 5: what Humble and newer read)."""
    import yaml

    total = sum(counts.values())
    info = {
        "version": 5,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": int(last - t0)},
        "starting_time": {"nanoseconds_since_epoch": int(t0)},
        "message_count": total,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": topic,
                    "type": type_,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": "",
                },
                "message_count": n,
            }
            for (topic, type_), n in counts.items()
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file.name],
        "files": [
            {
                "path": file.name,
                "starting_time": {"nanoseconds_since_epoch": int(t0)},
                "duration": {"nanoseconds": int(last - t0)},
                "message_count": total,
            }
        ],
    }
    (bag / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
