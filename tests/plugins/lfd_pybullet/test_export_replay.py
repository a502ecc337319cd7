"""An exported ROS 2 bag, read back with rosbags (an independent reader), replayed in the simulated cell."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.app.commands.export import demonstrated_scene
from lfd.io.export_ros2 import write_bag
from lfd.io.export_urscript import program, read_movel
from lfd.io.joint_program import JointLimits, build_program

pytestmark = pytest.mark.slow
pytest.importorskip("rosbags", reason="the rosbags package (the test extra) reads the exported bag back")


@pytest.fixture(scope="module")
def executor():
    ex = lfd.create("executor", "pybullet", render=False)
    yield ex
    ex.close()


def read_back(bag):
    """Per arm the joint trajectory, the gripper commands and the path, decoded by rosbags."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict = {}
    with Reader(bag) as reader:
        start = reader.start_time
        for conn, log_ns, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            arm = conn.topic.strip("/").split("/")[0].replace("_arm_controller", "")
            entry = out.setdefault(arm, {"switch_t": [], "switch": []})
            if conn.msgtype == "trajectory_msgs/msg/JointTrajectory":
                entry["names"] = list(msg.joint_names)
                entry["t"] = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points])
                entry["q"] = np.array([p.positions for p in msg.points])
            elif conn.msgtype == "std_msgs/msg/Bool":
                entry["switch_t"].append((log_ns - start) / 1e9)
                entry["switch"].append(bool(msg.data))
            elif conn.msgtype == "nav_msgs/msg/Path":
                entry["path"] = np.array(
                    [[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in msg.poses], float
                )
    for entry in out.values():  # the gripper state at each trajectory point, from the timed commands
        idx = np.searchsorted(entry["switch_t"], entry["t"] + 1e-9, side="right") - 1
        entry["gripper"] = np.array(entry["switch"])[np.maximum(idx, 0)]
    return out


def test_the_exported_joint_trajectory_performs_the_task_in_the_simulator(tmp_path, assembly, executor):
    scene = demonstrated_scene(assembly)
    report, plans = executor.joint_plan(assembly, scene)
    assert report.success, report.failed
    limits = {arm: JointLimits.of(executor.joint_limits(arm)) for arm in plans}
    programs = build_program(plans, {arm: executor.home_joints(arm) for arm in plans}, limits)
    bag = write_bag(assembly, tmp_path, programs, rate_hz=25.0, limits=limits)
    back = read_back(bag)
    assert sorted(back) == ["left", "right"]
    for arm, entry in back.items():
        assert entry["names"] == plans[arm]["names"] and entry["names"][0] == f"{arm}_shoulder_pan_joint"
        assert 10 < len(entry["t"]) / entry["t"][-1] <= 26  # at most about 25 points a second
        np.testing.assert_array_equal(entry["path"], assembly.arms[arm].trajectory.pose[:, :3])
        assert entry["switch"] == [False, True, False]  # at the start, grasp, release
    replayed = executor.replay(assembly, scene, back)
    assert replayed.success, (replayed.failed, replayed.details)
    assert replayed.details["replayed"] == "joint trajectories"


def test_the_urscript_frames_come_from_the_robot_model(assembly, executor):
    frames = executor.robot_frames("left")
    np.testing.assert_allclose(np.linalg.norm(frames["base"][3:]), 1.0)
    assert abs(frames["tcp"][2] - 0.1) < 0.05  # the vacuum gripper's length past the flange
    _, plans = executor.joint_plan(assembly, demonstrated_scene(assembly))
    limits = {arm: JointLimits.of(executor.joint_limits(arm)) for arm in plans}
    prog = build_program(plans, {arm: executor.home_joints(arm) for arm in plans}, limits)["left"]
    tips = executor.tip_poses("left", prog.q)
    text = program(assembly, "left", frames["base"], frames["tcp"], prog, tips, limits["left"])
    waypoints = read_movel(text, frames["base"])
    gaps = np.min(np.linalg.norm(waypoints[:, None, :3] - tips[None, :, :3], axis=2), axis=1)
    assert gaps.max() < 2e-6  # on the previewed plan's tool path (6 decimals)
