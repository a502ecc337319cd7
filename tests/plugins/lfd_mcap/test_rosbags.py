"""ROS 2 bags as rosbag2 writes them (rosbags, MCAP storage): folders, splits, tf, stamps, frames, grippers, objects."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from tests.plugins.lfd_mcap.rosbag import DEMO_SOURCE, T0_NS, Messages, demonstration, write_bag

pytest.importorskip("rosbags", reason="the rosbags package (the test extra) writes the bags")


@pytest.fixture(scope="module")
def m() -> Messages:
    return Messages()


@pytest.fixture(scope="module")
def demo(synth):
    return synth.recording(seed=3)


def source(path, **params):
    return lfd.create("source", "mcap", path=str(path), **{**DEMO_SOURCE, **params})


def assert_same_streams(rec, truth):
    for arm in ("left", "right"):
        got, want = rec.arms[arm], truth.arms[arm]
        np.testing.assert_allclose(got.t, want.t, atol=1e-9)
        np.testing.assert_allclose(got.pose[:, :3], want.pose[:, :3], atol=1e-9)
        dots = np.abs(np.sum(got.pose[:, 3:] * want.pose[:, 3:], axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=1e-9)
        assert got.gripper.tolist() == want.gripper.tolist()


def test_a_bag_folder_is_one_recording_named_by_the_folder(tmp_path, m, demo):
    bag = write_bag(tmp_path / "demo_3", demonstration(demo, m), m)
    (rec,) = source(bag).load()
    assert rec.name == "demo_3" and rec.meta["frame"] == "world" and rec.meta["time"] == "header"
    assert_same_streams(rec, demo)  # the right arm composed through world -> torso -> right_base -> right_tool
    assert [(o.name, o.size.tolist()) for o in rec.objects] == [(o.name, o.size.tolist()) for o in demo.objects]


def test_a_split_bag_is_the_same_recording_as_the_unsplit_one(tmp_path, m, demo):
    messages = demonstration(demo, m)
    whole = source(write_bag(tmp_path / "whole" / "demo", messages, m)).load()[0]
    split = source(write_bag(tmp_path / "split" / "demo", messages, m, parts=3)).load()[0]
    assert len(split.meta["files"]) == 3 and split.name == whole.name == "demo"
    for arm in ("left", "right"):
        np.testing.assert_array_equal(split.arms[arm].t, whole.arms[arm].t)
        np.testing.assert_array_equal(split.arms[arm].pose, whole.arms[arm].pose)
        np.testing.assert_array_equal(split.arms[arm].gripper, whole.arms[arm].gripper)


def test_loose_split_files_are_grouped_by_name(tmp_path, m, demo):
    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, parts=2)
    (bag / "metadata.yaml").unlink()
    for f in bag.glob("*.mcap"):
        shutil.move(str(f), tmp_path / f.name)
    shutil.rmtree(bag)
    (rec,) = source(tmp_path).load()
    assert rec.name == "demo" and len(rec.meta["files"]) == 2
    assert_same_streams(rec, demo)


def test_a_folder_of_bag_folders_is_searched_recursively_with_a_pattern(tmp_path, m, synth):
    for seed in (1, 2, 3):
        write_bag(
            tmp_path / "cell" / f"day{seed % 2}" / f"demo_{seed}", demonstration(synth.recording(seed=seed), m), m
        )
    (tmp_path / "cell" / "notes.txt").write_text("not a bag")
    recs = source(tmp_path / "cell").load()
    assert sorted(r.name for r in recs) == ["demo_1", "demo_2", "demo_3"]
    recs = source(tmp_path / "cell", pattern="day1/*").load()
    assert sorted(r.name for r in recs) == ["demo_1", "demo_3"]


def test_poses_in_another_frame_are_brought_into_the_base_frame_through_tf(tmp_path, m, demo):
    from tests.plugins.lfd_mcap.rosbag import RIGHT_BASE, TORSO, _compose, _invert

    messages = demonstration(demo, m)
    base = _compose(TORSO, RIGHT_BASE)  # the left poses published in right_base instead of world
    moved = [
        (topic, type_, ns, m.pose_stamped(ns, "right_base", _compose(_invert(base), _pose(msg))))
        if topic == "/left/ee_pose"
        else (topic, type_, ns, msg)
        for topic, type_, ns, msg in messages
    ]
    (rec,) = source(write_bag(tmp_path / "demo", moved, m)).load()
    assert_same_streams(rec, demo)


def test_two_base_frames_without_tf_are_refused(tmp_path, m, demo):
    messages = [
        (t, ty, ns, m.pose_stamped(ns, "left_base", _pose(msg)) if t == "/left/ee_pose" else msg)
        for t, ty, ns, msg in demonstration(demo, m)
        if t not in ("/tf", "/tf_static")
    ]
    right = [
        ("/right/ee_pose", "geometry_msgs/msg/PoseStamped", int(ns), m.pose_stamped(int(ns), "right_base", p))
        for ns, p in zip(T0_NS + np.round(demo.arms["right"].t * 1e9).astype(np.int64), demo.arms["right"].pose)
    ]
    bag = write_bag(tmp_path / "demo", messages + right, m)
    with pytest.raises(DataError, match=r"right arm's poses are in frame 'right_base', the base frame is 'left_base'"):
        right = {**DEMO_SOURCE["right"], "pose_topic": "/right/ee_pose", "parent_frame": None, "child_frame": None}
        source(bag, base_frame=None, right=right).load()


def test_a_tf_chain_that_does_not_exist_names_the_frames(tmp_path, m, demo):
    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m)
    with pytest.raises(DataError, match=r"no transform chain from frame 'world' to frame 'gripper'.*'right_tool'"):
        source(bag, right={**DEMO_SOURCE["right"], "child_frame": "gripper"}).load()
    with pytest.raises(DataError, match=r"expected source.right.parent_frame and source.right.child_frame"):
        source(bag, right={**DEMO_SOURCE["right"], "child_frame": None}).load()


def test_header_stamps_are_the_time_base_and_log_times_an_option(tmp_path, m, demo):
    late = [(t, ty, ns + (5_000_000 if t == "/left/ee_pose" else 0), msg) for t, ty, ns, msg in demonstration(demo, m)]
    bag = write_bag(tmp_path / "demo", late, m)  # logged 5 ms after their stamps
    by_stamp = source(bag).load()[0].arms["left"]
    by_log = source(bag, time="log").load()[0].arms["left"]
    np.testing.assert_allclose(by_stamp.t, demo.arms["left"].t, atol=1e-9)
    np.testing.assert_allclose(by_log.t - by_log.t[0], demo.arms["left"].t, atol=1e-9)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("back", r"the stamps of topic '/left/ee_pose' go back from .* expected increasing header.stamp"),
        ("twice", r"topic '/left/ee_pose' has the same message twice at t = .*recorded twice over"),
        ("jump", r"topic '/left/ee_pose' jumps by 7\.0\d+ s at t = .*A clock jump"),
    ],
)
def test_bad_stamps_are_named_with_the_topic_and_the_time(tmp_path, m, demo, change, message):
    messages = demonstration(demo, m)
    poses = [k for k, x in enumerate(messages) if x[0] == "/left/ee_pose"]
    k = poses[50]
    topic, type_, ns, msg = messages[k]
    if change == "back":
        messages[k] = (topic, type_, ns, m.pose_stamped(ns - 200_000_000, "world", _pose(msg)))
    elif change == "twice":
        before = messages[poses[49]]
        messages[k] = (topic, type_, ns, m.pose_stamped(_stamp(before[3]), "world", _pose(before[3])))
    else:
        for j in poses[50:]:
            t, ty, n, x = messages[j]
            messages[j] = (t, ty, n, m.pose_stamped(_stamp(x) + 7_000_000_000, "world", _pose(x)))
    with pytest.raises(DataError, match=message):
        source(write_bag(tmp_path / "demo", messages, m)).load()


def test_split_files_that_overlap_or_leave_a_gap_are_refused(tmp_path, m, demo):
    import yaml

    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, parts=2)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"]["relative_file_paths"].reverse()  # out of order
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(DataError, match=r"its split files out of order: demo_1.mcap runs .* demo_0.mcap, starts"):
        source(bag).load()
    messages = demonstration(demo, m)
    cut = len(messages) // 2  # a missing middle part: the second half logged 3 s later
    gap = messages[:cut] + [(t, ty, ns + 3_000_000_000, x) for t, ty, ns, x in messages[cut:]]
    with pytest.raises(DataError, match=r"a gap of 3\.\d+ s between the split files demo_0.mcap .* and demo_1.mcap"):
        source(write_bag(tmp_path / "gap" / "demo", gap, m, parts=2), time="log").load()


def test_grippers_from_a_joint_state_width_and_from_gripper_commands(tmp_path, m, demo):
    messages = [x for x in demonstration(demo, m) if x[0] != "/left/gripper"]
    ns = T0_NS + np.round(demo.arms["left"].t * 1e9).astype(np.int64)
    closed = demo.arms["left"].gripper
    for k in range(len(ns)):
        if k == 0 or closed[k] != closed[k - 1]:
            messages.append(
                (
                    "/left/gripper_cmd",
                    "control_msgs/msg/GripperCommand",
                    int(ns[k]),
                    m.gripper_command(0.0 if closed[k] else 0.05),
                )
            )
    bag = write_bag(tmp_path / "demo", messages, m)
    left = {**DEMO_SOURCE["left"], "gripper_topic": "/left/gripper_cmd", "gripper_threshold": 0.01}
    (rec,) = source(bag, left=left).load()
    assert_same_streams(rec, demo)  # right: JointState finger width; left: GripperCommand position
    with pytest.raises(DataError, match=r"gripper_joint to name its finger joint, received 'thumb'.*'right_finger'"):
        source(bag, left=left, right={**DEMO_SOURCE["right"], "gripper_joint": "thumb"}).load()


def test_objects_from_a_sidecar_file_when_the_bag_has_none(tmp_path, m, demo):
    messages = [x for x in demonstration(demo, m) if x[0] != "/objects"]
    bag = write_bag(tmp_path / "demo", messages, m)
    assert source(bag, objects_topic=None).load()[0].objects == ()
    sidecar = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in demo.objects]
    (tmp_path / "demo.objects.json").write_text(json.dumps({"objects": sidecar}))
    rec = source(bag, objects_topic=None).load()[0]
    assert [o.name for o in rec.objects] == [o.name for o in demo.objects]
    np.testing.assert_allclose(rec.objects[0].pose, demo.objects[0].pose)


def test_other_pose_types_are_read_alike(tmp_path, m, demo):
    messages = [
        (t, "geometry_msgs/msg/PoseWithCovarianceStamped", ns, m.pose_with_covariance(ns, "world", _pose(x)))
        if t == "/left/ee_pose"
        else (t, ty, ns, x)
        for t, ty, ns, x in demonstration(demo, m)
    ]
    (rec,) = source(write_bag(tmp_path / "demo", messages, m)).load()
    assert_same_streams(rec, demo)


def test_a_learned_task_from_bags_equals_the_one_from_split_bags(tmp_path, m, synth):
    from lfd.learning.arms import LearningStages, learn_arms

    for seed in (1, 2, 3):
        messages = demonstration(synth.recording(seed=seed), m)
        write_bag(tmp_path / "whole" / f"demo_{seed}", messages, m)
        write_bag(tmp_path / "split" / f"demo_{seed}", messages, m, parts=2)
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper"),
        lfd.create("gmm", "numpy", n_components=5, random_state=0),
    )
    whole = learn_arms(source(tmp_path / "whole").load(), stages, 100)
    split = learn_arms(source(tmp_path / "split").load(), stages, 100)
    for arm in ("left", "right"):
        assert split[arm].rmse_position_m == whole[arm].rmse_position_m
        np.testing.assert_array_equal(split[arm].trajectory.pose, whole[arm].trajectory.pose)


def _pose(msg) -> np.ndarray:
    p = msg.pose.pose if hasattr(msg.pose, "pose") else msg.pose
    return np.array(
        [p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
    )


def _stamp(msg) -> int:
    return int(msg.header.stamp.sec) * 10**9 + int(msg.header.stamp.nanosec)


def test_the_rosbags_reader_reads_what_the_helper_wrote(tmp_path, m, demo):
    """The test bags are real rosbag2 bags: rosbags' own reader (an independent implementation) opens them."""
    from rosbags.rosbag2 import Reader

    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, parts=2)
    with Reader(bag) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        count = sum(1 for _ in reader.messages())
    assert topics["/tf"] == "tf2_msgs/msg/TFMessage" and topics["/objects"] == "vision_msgs/msg/Detection3DArray"
    assert count == len(demonstration(demo, m))


def test_a_bag_with_wall_clock_stamps_dates_its_recording_by_its_first_stamp(tmp_path, m, demo):
    """The recordings store dates a file by meta["recorded_at_ns"]: a bag's first stamp when stamps are dates."""
    (rec,) = source(write_bag(tmp_path / "dated", demonstration(demo, m), m)).load()
    assert rec.meta["recorded_at_ns"] == T0_NS + round(float(demo.arms["left"].t[0]) * 1e9)
    simulated = demonstration(demo, m, offset_ns=5_000_000_000)  # use_sim_time: stamps 5 s after 1970
    (rec,) = source(write_bag(tmp_path / "sim_time", simulated, m)).load()
    assert "recorded_at_ns" not in rec.meta  # not a date: the file is dated when it is imported
