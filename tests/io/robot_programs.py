"""Helpers of the robot-program tests: a previewed plan like the executor's, joint_trajectory_controller's rules.

:func:`preview_like_plan` builds per arm what ``PybulletExecutor.joint_plan`` returns (125 Hz joint
targets, the arms one after the other, a dwell before each gripper switch with the velocity
stepping to zero, as the executor's targets do). :func:`jtc_problems` applies the acceptance rules of
ros2_control's joint_trajectory_controller (``validate_trajectory_msg`` and its start-state handling)
to a decoded ``trajectory_msgs/msg/JointTrajectory``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.io.joint_program import JointLimits
from lfd_pybullet.limits import joint_limits

#: the UR10's limits as the cell's robot model states them (its URDF's numbers, example-robot-data)
UR10 = JointLimits.of(
    joint_limits("ur10", np.full(6, -np.pi), np.full(6, np.pi), np.array([2.16, 2.16, 3.15, 3.2, 3.2, 3.2]))
)
HOME = np.array([0.2036, -1.8023, 2.4186, -2.1870, -1.5708, -1.3672])
DT = 0.008


def _arm_plan(arm: str, t0: float, q0: np.ndarray, reach: np.ndarray, speed: float) -> dict[str, Any]:
    """Dwell at q0, straight to q0 + reach at ``speed`` (rad/s, the largest joint), dwell, switch, back, dwell."""
    steps = int(np.ceil(np.max(np.abs(reach)) / speed / DT))
    out = np.linspace(0.0, 1.0, steps + 1)[1:, None] * reach
    dwell = 50
    q = np.vstack([np.repeat(q0[None], dwell, 0), q0 + out, np.repeat((q0 + reach)[None], dwell, 0)])
    q = np.vstack([q, q0 + reach - out, np.repeat(q0[None], dwell, 0)])
    grip = np.zeros(len(q), bool)
    grip[dwell + steps + dwell : 2 * dwell + 2 * steps] = True  # switched on after the dwell at the far end
    t = t0 + DT * np.arange(1, len(q) + 1)
    return {"names": [f"{arm}_{n}" for n in JOINTS], "t": t, "q": q, "gripper": grip}


JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]


def preview_like_plan(speed: float = 1.5) -> dict[str, dict[str, Any]]:
    """Both arms' previewed plan: the left from the home configuration, the right from a mirrored one."""
    left = _arm_plan("left", 0.0, HOME + 0.05, np.array([0.6, 0.3, -0.4, 0.1, 0.0, 0.6]), speed)
    right_home = HOME * np.array([-1, 1, 1, 1, 1, -1])
    right = _arm_plan(
        "right", float(left["t"][-1]), right_home - 0.05, np.array([-0.5, 0.2, -0.3, 0.2, 0.0, 0.5]), speed
    )
    return {"left": left, "right": right}


def starts() -> dict[str, np.ndarray]:
    return {"left": HOME.copy(), "right": HOME * np.array([-1, 1, 1, 1, 1, -1])}


def seconds(d: Any) -> float:
    return float(d.sec) + float(d.nanosec) * 1e-9


def jtc_problems(msg: Any, names: list[str], start: np.ndarray, limits: JointLimits, tol: float = 0.01) -> list[str]:
    """What joint_trajectory_controller would refuse in ``msg`` (rosbags-decoded), or hold against it.

    - the header stamp is zero ("start when received"); a non-zero stamp must not lie in the past (a
      bag replayed later always does);
    - the joint names are the controller's, each once;
    - every point has one position per joint, and velocities, accelerations and efforts either for
      every joint or for none, the same fields in every point;
    - ``time_from_start`` strictly increasing, the first above zero;
    - the start state: the robot standing at ``start``, the first point within ``tol`` (rad) of it and
      reachable from it in its time (the controller interpolates from where the robot stands), and
      every step from there on within the velocity and acceleration limits.
    """
    problems = []
    if seconds(msg.header.stamp) != 0.0:
        problems.append(f"header.stamp is {seconds(msg.header.stamp)}, not zero: it ends in the past when replayed")
    if list(msg.joint_names) != names or len(set(msg.joint_names)) != len(names):
        problems.append(f"joint_names {list(msg.joint_names)} are not the controller's {names}")
    points = list(msg.points)
    if not points:
        return [*problems, "no points"]
    n = len(names)
    shapes = set()
    for k, p in enumerate(points):
        if len(p.positions) != n:
            problems.append(f"point {k} has {len(p.positions)} positions for {n} joints")
        sizes = (len(p.velocities), len(p.accelerations), len(p.effort))
        if any(s not in (0, n) for s in sizes):
            problems.append(f"point {k} has velocities/accelerations/effort of sizes {sizes} for {n} joints")
        shapes.add(sizes)
    if len(shapes) > 1:
        problems.append(f"the points differ in their fields: {sorted(shapes)}")
    t = np.array([seconds(p.time_from_start) for p in points])
    if t[0] <= 0:
        problems.append(f"the first point is at time_from_start {t[0]}: the robot would jump there")
    if np.any(np.diff(t) <= 0):
        problems.append("time_from_start does not increase strictly")
    q = np.array([list(p.positions) for p in points])
    if np.max(np.abs(q[0] - start)) > tol:
        problems.append(f"the first point is {np.max(np.abs(q[0] - start)):.4f} rad from the start configuration")
    tt, qq = np.r_[0.0, t], np.vstack([start, q])
    if np.any(np.diff(tt) <= 0):
        return problems
    w = np.diff(qq, axis=0) / np.diff(tt)[:, None]
    if np.any(np.abs(w) > limits.velocity + 1e-9):
        k = int(np.argwhere(np.abs(w) > limits.velocity + 1e-9)[0][0])
        problems.append(f"the step to the point at {tt[k + 1]:.3f} s is beyond the velocity limits")
    acc = (w[1:] - w[:-1]) / ((np.diff(tt)[1:] + np.diff(tt)[:-1]) / 2)[:, None]
    if np.any(np.abs(acc) > limits.acceleration + 1e-9):
        k = int(np.argwhere(np.abs(acc) > limits.acceleration + 1e-9)[0][0])
        problems.append(f"the point at {tt[k + 1]:.3f} s is beyond the acceleration limits")
    if np.any(q < limits.lower) or np.any(q > limits.upper):
        problems.append("a point is beyond the position limits")
    return problems


def read_trajectories(bag: Any) -> dict[str, Any]:
    """Per arm the decoded JointTrajectory and the gripper commands ``[(log time s from the bag's start, data)]``."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, Any] = {}
    with Reader(bag) as reader:
        start = reader.start_time
        for conn, log_ns, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            arm = conn.topic.strip("/").split("/")[0].replace("_arm_controller", "")
            entry = out.setdefault(arm, {"gripper": []})
            if conn.msgtype == "trajectory_msgs/msg/JointTrajectory":
                entry["trajectory"] = msg
            elif conn.msgtype == "std_msgs/msg/Bool":
                entry["gripper"].append(((log_ns - start) / 1e9, bool(msg.data)))
    return out
