"""The ``mcap`` source: lfd recordings and ROS 2 bags written with mcap-ros2-support's writer."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import lfd
from lfd import load_recordings
from lfd.errors import DataError, ParameterError, StageUnavailableError
from lfd.io.recordings import recordings_equal
from lfd.io.store import RecordingStore
from tests.conftest import REPO
from tests.io.helpers import make_recording, unit_quaternions

SEP = "=" * 80
TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
HEADER = f"MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n{SEP}\n{TIME}"
POSE_STAMPED = "\n".join(
    [
        "std_msgs/Header header",
        "geometry_msgs/Pose pose",
        SEP,
        HEADER,
        SEP,
        "MSG: geometry_msgs/Pose",
        "Point position",
        "Quaternion orientation",
        SEP,
        "MSG: geometry_msgs/Point",
        "float64 x",
        "float64 y",
        "float64 z",
        SEP,
        "MSG: geometry_msgs/Quaternion",
        "float64 x 0",
        "float64 y 0",
        "float64 z 0",
        "float64 w 1",
    ]
)
JOINT_STATE = "\n".join(
    [
        "std_msgs/Header header",
        "string[] name",
        "float64[] position",
        "float64[] velocity",
        "float64[] effort",
        SEP,
        HEADER,
    ]
)
BOOL, STRING = "bool data", "string data"
T0_NS = 1_700_000_000_000_000_000


def _header(ns: int) -> dict:
    return {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": "world"}


def write_bag(
    path: Path,
    seed: int = 0,
    n: int = 30,
    skip: tuple[str, ...] = (),
    objects: str | None = None,
    empty: tuple[str, ...] = (),
) -> dict:
    """A dual-arm bag: poses every 10 ms, grippers closing at sample 10 (left) and 20 (right),
    joint states for both arms every 20 ms and one with the left arm only. Returns what was written."""
    from mcap_ros2.writer import Writer

    rng = np.random.default_rng(seed)
    truth: dict = {"ns": T0_NS + 5_000_000 + np.arange(n, dtype=np.int64) * 10_000_000}
    with open(path, "wb") as f:
        w = Writer(f)
        schemas = {
            "pose": w.register_msgdef("geometry_msgs/msg/PoseStamped", POSE_STAMPED),
            "bool": w.register_msgdef("std_msgs/msg/Bool", BOOL),
            "joints": w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE),
            "string": w.register_msgdef("std_msgs/msg/String", STRING),
        }
        for topic in empty:  # a channel without messages
            w._writer.register_channel(topic, "cdr", schemas["pose"].id)
        for arm, closes in (("left", 10), ("right", 20)):
            pose = np.column_stack([rng.normal(size=(n, 3)), unit_quaternions(rng, n)])
            truth[arm] = pose
            if f"/{arm}/ee_pose" not in skip:
                for ns, p in zip(truth["ns"], pose):
                    w.write_message(
                        f"/{arm}/ee_pose",
                        schemas["pose"],
                        {
                            "header": _header(int(ns)),
                            "pose": {"position": dict(zip("xyz", p[:3])), "orientation": dict(zip("xyzw", p[3:]))},
                        },
                        log_time=int(ns),
                    )
            if f"/{arm}/gripper" not in skip:
                for k, value in ((3, False), (closes, True)):  # nothing before sample 3: held as open
                    w.write_message(
                        f"/{arm}/gripper", schemas["bool"], {"data": value}, log_time=int(truth["ns"][k]) - 1000
                    )
        names = [f"{a}_joint_{j}" for a in ("right", "left") for j in range(3)]
        truth["joints"] = rng.normal(size=(n // 2, 6))
        for k, q in enumerate(truth["joints"]):
            w.write_message(
                "/joint_states",
                schemas["joints"],
                {"header": _header(0), "name": names, "position": q.tolist(), "velocity": [], "effort": []},
                log_time=T0_NS + k * 20_000_000,
            )
        w.write_message(
            "/joint_states",
            schemas["joints"],
            {"header": _header(0), "name": names[3:], "position": [9.0, 9.0, 9.0], "velocity": [], "effort": []},
            log_time=T0_NS + 1_000_000,
        )  # left only: not held for the right arm
        if objects is not None:
            w.write_message("/objects", schemas["string"], {"data": objects}, log_time=T0_NS)
        w.finish()
    return truth


OBJECTS = json.dumps(
    [
        {"name": "A", "pose": [0.1, 0.2, 0.3, 0, 0, 0, 1], "size": [0.05, 0.05, 0.1]},
        {"name": "C", "pose": [0.4, 0.0, 0.0, 0, 0, 0, 1], "size": [0.2, 0.2, 0.02]},
    ]
)


def bag_source(path: Path, **params) -> object:
    return lfd.create("source", "mcap", path=str(path), joint_states_topic="/joint_states", **params)


def test_mcap_is_a_registered_source_with_a_matching_config():
    assert "mcap" in lfd.available("source")
    conf = yaml.safe_load((REPO / "conf" / "source" / "mcap.yaml").read_text())
    from lfd_mcap.source import McapSource

    defaults = McapSource.default_params()
    assert conf.pop("name") == "mcap" and conf.pop("path") == "${paths.recordings}"
    assert conf.pop("perception") == "${perception}"  # source.cloud_topic's perception: the configured one
    # the None default of left / right means exactly the YAML's keys (ARM_KEYS with the arm's name)
    source = McapSource()
    for arm in ("left", "right"):
        resolved = source.arm(arm)
        resolved.pop("role")
        assert conf.pop(arm) == resolved
    assert conf == {k: v for k, v in defaults.items() if k not in ("path", "left", "right", "perception")}
    assert set(McapSource.param_names()) == set(conf) | {"path", "left", "right", "perception"}


def test_reads_lfd_recordings_exactly(tmp_path):
    recs = [make_recording(s, name=f"r{s}") for s in (1, 2, 3)]
    RecordingStore(tmp_path).append(recs)
    assert recordings_equal(lfd.create("source", "mcap", path=str(tmp_path)).load(), recs)


def test_reads_a_ros2_bag(tmp_path):
    truth = write_bag(tmp_path / "bag.mcap", objects=OBJECTS)
    (rec,) = bag_source(tmp_path / "bag.mcap", objects_topic="/objects").load()
    left, right = rec.arms["left"], rec.arms["right"]
    np.testing.assert_array_equal(left.t, (truth["ns"] - truth["ns"][0]) / 1e9)
    np.testing.assert_array_equal(left.pose, truth["left"])
    np.testing.assert_array_equal(right.pose, truth["right"])
    assert left.gripper.tolist() == [k >= 10 for k in range(30)]
    assert right.gripper.tolist() == [k >= 20 for k in range(30)]
    # joints: names split by prefix, in the message's order; last full message held
    held = truth["joints"][np.minimum((truth["ns"] - T0_NS) // 20_000_000, 14)]
    np.testing.assert_array_equal(right.joints, held[:, :3])
    np.testing.assert_array_equal(left.joints[2:], held[2:, 3:])
    # the left-only message (at 1 ms) is the last one before samples 0 and 1 (5 and 15 ms)
    assert left.joints[:2].tolist() == [[9.0, 9.0, 9.0]] * 2
    assert [(o.name, o.size.tolist()) for o in rec.objects] == [("A", [0.05, 0.05, 0.1]), ("C", [0.2, 0.2, 0.02])]
    assert rec.name == "bag" and rec.meta["source"] == "ros2"


def test_load_recordings_reads_bags_with_the_default_topics(tmp_path):
    write_bag(tmp_path / "a.mcap", seed=1)
    write_bag(tmp_path / "b.mcap", seed=2)
    recs = lfd.load_recordings(tmp_path)
    assert [r.name for r in recs] == ["a", "b"]
    assert recs[0].arms["left"].joints is None  # joint_states_topic defaults to null
    assert not np.array_equal(recs[0].arms["left"].pose, recs[1].arms["left"].pose)


def test_a_single_arm_bag_with_the_other_arm_switched_off(tmp_path):
    write_bag(tmp_path / "bag.mcap", skip=("/right/ee_pose", "/right/gripper"))
    (rec,) = bag_source(tmp_path / "bag.mcap", right={"pose_topic": None, "gripper_topic": None}).load()
    assert list(rec.arms) == ["left"]


def test_a_missing_topic_lists_the_topics_of_the_bag(tmp_path):
    write_bag(tmp_path / "bag.mcap", skip=("/right/ee_pose",))
    with pytest.raises(
        DataError,
        match=r"bag\.mcap' has no topic '/right/ee_pose' \(source\.right\.pose_topic\).*"
        r"/joint_states \(sensor_msgs/msg/JointState\), /left/ee_pose .*or to null",
    ):
        bag_source(tmp_path / "bag.mcap").load()


def test_a_topic_of_the_wrong_type(tmp_path):
    write_bag(tmp_path / "bag.mcap")
    with pytest.raises(
        DataError,
        match=r"topic '/left/gripper' \(source\.left\.pose_topic\) has the type "
        r"std_msgs/msg/Bool: expected geometry_msgs/msg/PoseStamped",
    ):
        bag_source(tmp_path / "bag.mcap", left={"pose_topic": "/left/gripper"}).load()


def test_no_pose_topic_at_all(tmp_path):
    write_bag(tmp_path / "bag.mcap")
    with pytest.raises(DataError, match=r"no pose topic is configured.*received both null"):
        bag_source(tmp_path / "bag.mcap", left={"pose_topic": None}, right={"pose_topic": None}).load()


def test_lfd_0_1_s_flat_names_still_win_and_warn(tmp_path):
    write_bag(tmp_path / "bag.mcap")
    with pytest.warns(
        DeprecationWarning,
        match=r"source\.left_pose_topic is deprecated since lfd 0\.2\.0 and will be removed in lfd 0\.3\.0: "
        r"use source\.left\.pose_topic",
    ):
        source = bag_source(tmp_path / "bag.mcap", left_pose_topic="/left/gripper")
        with pytest.raises(DataError, match=r"topic '/left/gripper' \(source\.left_pose_topic\) has the type"):
            source.load()


def test_a_pose_topic_without_messages(tmp_path):
    write_bag(tmp_path / "bag.mcap", skip=("/right/ee_pose",), empty=("/right/ee_pose",))
    with pytest.raises(DataError, match=r"pose topic '/right/ee_pose' of the right arm has no messages"):
        bag_source(tmp_path / "bag.mcap").load()


def test_joint_prefix_that_matches_nothing(tmp_path):
    write_bag(tmp_path / "bag.mcap")
    with pytest.raises(DataError, match=r"no joint of the left arm.*starting with 'l_'.*'left_joint_0'"):
        bag_source(tmp_path / "bag.mcap", left={"joint_prefix": "l_"}).load()


def test_objects_that_are_not_lfd_json(tmp_path):
    write_bag(tmp_path / "bag.mcap", objects='[{"name": "A"}]')
    with pytest.raises(DataError, match=r"objects message is not lfd's JSON list \(KeyError.*objects_topic=null"):
        bag_source(tmp_path / "bag.mcap", objects_topic="/objects").load()


def test_without_mcap_ros2_the_error_names_the_extra(tmp_path, monkeypatch):
    write_bag(tmp_path / "bag.mcap")
    monkeypatch.setitem(sys.modules, "mcap_ros2.decoder", None)  # makes the import fail
    with pytest.raises(StageUnavailableError, match=r"needs the mcap-ros2-support package.*pip install 'lfd\[ros\]'"):
        load_recordings(tmp_path / "bag.mcap")


def test_path_errors(tmp_path):
    with pytest.raises(DataError, match=r"McapSource has no path.*Set source\.path"):
        lfd.create("source", "mcap").load()
    with pytest.raises(DataError, match=r"found no MCAP file.*received a folder without \.mcap files"):
        lfd.create("source", "mcap", path=str(tmp_path)).load()
    with pytest.raises(DataError, match=r"found no MCAP file.*received a path that does not exist"):
        lfd.create("source", "mcap", path=str(tmp_path / "gone.mcap")).load()


def test_parameter_checks():
    with pytest.raises(ParameterError, match=r"The 'left_pose_topic' parameter of McapSource must be a str or None"):
        lfd.create("source", "mcap", path="x", left_pose_topic=3)


def test_registration_does_not_import_mcap():
    code = (
        "import sys, lfd_mcap\n"
        "class R:\n    def add(self, *a): self.added = a\n"
        "r = R(); lfd_mcap.lfd_register(registry=r)\n"
        "print(r.added[:2], [m for m in ('mcap', 'mcap_ros2') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "('source', 'mcap') []"


# ---------------------------------------------------------------------------------------- damaged and odd bags
def left_only(path: Path) -> object:
    """A source reading only the left arm's poses."""
    right = {"pose_topic": None, "gripper_topic": None}
    return lfd.create("source", "mcap", path=str(path), left={"gripper_topic": None}, right=right)


def test_log_times_beyond_2_63_ns_are_read(tmp_path):
    """MCAP log times are unsigned 64-bit: times past int64's end (year 2262) read as well."""
    from mcap_ros2.writer import Writer

    start = 2**63 + 5
    with open(tmp_path / "late.mcap", "wb") as f:
        w = Writer(f)
        pose = w.register_msgdef("geometry_msgs/msg/PoseStamped", POSE_STAMPED)
        for k in range(6):
            msg = {"header": _header(0), "pose": {"position": {"x": k}, "orientation": {"w": 1.0}}}
            w.write_message("/left/ee_pose", pose, msg, log_time=start + k * 10_000_000)
        w.finish()
    (rec,) = left_only(tmp_path / "late.mcap").load()
    np.testing.assert_allclose(rec.arms["left"].t, np.arange(6) * 0.01)


def test_a_topic_whose_messages_lack_the_fields_of_its_type(tmp_path):
    from mcap_ros2.writer import Writer

    with open(tmp_path / "odd.mcap", "wb") as f:
        w = Writer(f)
        fake = w.register_msgdef("geometry_msgs/msg/PoseStamped", BOOL)  # the name of a pose, the fields of a bool
        for k in range(6):
            w.write_message("/left/ee_pose", fake, {"data": True}, log_time=T0_NS + k)
        w.finish()
    with pytest.raises(
        DataError,
        match=r"odd\.mcap': the messages on '/left/ee_pose' \(source\.left\.pose_topic\) cannot be read as "
        r"geometry_msgs/msg/PoseStamped: expected its fields, received messages that fail with AttributeError",
    ):
        left_only(tmp_path / "odd.mcap").load()


def test_a_schema_that_does_not_parse(tmp_path):
    from mcap.writer import Writer

    with open(tmp_path / "bad-schema.mcap", "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        schema = w.register_schema("geometry_msgs/msg/PoseStamped", "ros2msg", b"not a ros2 message definition ===")
        channel = w.register_channel("/left/ee_pose", "cdr", schema)
        w.add_message(channel, log_time=1, data=b"\x00\x01\x00\x00", publish_time=1)
        w.finish()
    with pytest.raises(DataError, match=r"bad-schema\.mcap': the schema of topic '/left/ee_pose' cannot be parsed"):
        left_only(tmp_path / "bad-schema.mcap").load()


@pytest.mark.parametrize(
    ("objects", "pattern"),
    [
        ("[" * 5000 + "]" * 5000, r"the objects message is not lfd's JSON list \(RecursionError"),
        (
            '[{"name": "A", "pose": [NaN, 0, 0, 0, 0, 0, 1], "size": [1, 1, 1]}]',
            r"object 'A' of the objects message is not finite",
        ),
        (
            '[{"name": "A", "pose": [0, 0, 0, 0, 0, 0, 1], "size": [1, 1]}]',
            r"the objects message is not lfd's JSON list \(DataError: ObjectObservation\('A'\)\.size",
        ),
        ("3.5", r"the objects message is not lfd's JSON list \(TypeError"),
    ],
)
def test_objects_messages_that_are_not_usable(tmp_path, objects, pattern):
    write_bag(tmp_path / "bag.mcap", objects=objects)
    with pytest.raises(DataError, match=r"bag\.mcap': " + pattern):
        bag_source(tmp_path / "bag.mcap", objects_topic="/objects").load()


def test_joint_states_without_a_complete_message():
    from types import SimpleNamespace

    from lfd_mcap.messages import Clock, arm_joints

    messages = [(0, SimpleNamespace(name=["left_a", "left_b"], position=[0.1]))]  # left_b never has a value
    with pytest.raises(DataError, match=r"no joint-state message carries every joint of the left arm"):
        arm_joints("x.mcap", messages, np.array([0.0]), "left_", "left", Clock(False, 0, 0))
