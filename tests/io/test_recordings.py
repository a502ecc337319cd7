"""Recording files (lfd/io/recordings.py) and lfd.load_recordings, on real MCAP files."""

from __future__ import annotations

import json

import numpy as np
import pytest

import lfd
from lfd import load_recordings
from lfd.errors import DataError, PluginError
from lfd.io.mcap import JsonMcapWriter, npy_bytes
from lfd.io.recordings import MANIFEST, read_recording, recordings_equal, save_recording
from lfd.types import ArmStream, Recording
from tests.io.helpers import conforms, foxglove_problems, make_recording, read_messages, saved_recording, schema_of


def test_round_trip_is_exact(tmp_path):
    rec = make_recording(1, name="teacher 1 / take #2")
    # awkward values that a lossy format would change: -0.0, a subnormal, the float after 1.0
    pose = np.array(rec.arms["right"].pose)
    pose[0, :3] = [-0.0, 5e-324, np.nextafter(1.0, 2.0)]
    rec = Recording(
        arms={**rec.arms, "right": ArmStream(rec.arms["right"].t, pose, rec.arms["right"].gripper)},
        objects=rec.objects,
        teacher=rec.teacher,
        name=rec.name,
        meta=rec.meta,
    )
    back = read_recording(save_recording(rec, tmp_path / "one.mcap"))
    assert recordings_equal([rec], [back])
    assert back.arms["left"].joints is not None and back.arms["right"].joints is None
    assert back.arms["left"].gripper.dtype == bool
    assert back.arms["right"].pose[0, 0].tobytes() == np.float64(-0.0).tobytes()
    assert back.meta == rec.meta and back.teacher == "teacher-1" and [o.name for o in back.objects] == ["A", "B"]


def test_round_trip_of_negative_times_and_no_objects(tmp_path):
    rec = make_recording(2, t0=-3.0, joints=False)
    rec = Recording(arms=rec.arms, objects=(), teacher="", name="neg", meta={})
    path = save_recording(rec, tmp_path / "neg.mcap")
    assert recordings_equal([rec], [read_recording(path)])
    times = [m[2] for m in read_messages(path)["/left/ee_pose"]]
    assert min(times) >= 0 and times == sorted(times)  # shifted onto MCAP's unsigned clock, order kept


def test_recording_file_is_foxglove_layout(tmp_path):
    rec = make_recording(3)
    path = save_recording(rec, tmp_path / "fox.mcap")
    msgs = read_messages(path)
    expect = {
        "/left/ee_pose": "foxglove.PoseInFrame",
        "/left/path": "foxglove.PosesInFrame",
        "/scene/objects": "foxglove.SceneUpdate",
        "/left/gripper": "lfd.Bool",
        "/left/joints": "lfd.JointState",
        "/objects": "lfd.Objects",
        "/lfd/recording": "lfd.Recording",
        "/right/ee_pose": "foxglove.PoseInFrame",
    }
    for topic, schema in expect.items():
        assert msgs[topic][0][0] == schema and msgs[topic][0][1] == "jsonschema"
    assert "/right/joints" not in msgs
    left = rec.arms["left"]
    assert len(msgs["/left/ee_pose"]) == len(left) == len(msgs["/left/gripper"])
    first = msgs["/left/ee_pose"][5][3]
    assert first["pose"]["orientation"]["w"] == left.pose[5, 6] and first["pose"]["position"]["x"] == left.pose[5, 0]
    dated = msgs["/lfd/recording"][0][3]["recorded_at_ns"]  # no meta["recorded_at_ns"]: dated as it is written
    assert msgs["/left/ee_pose"][5][2] == dated + round(left.t[5] * 1e9)
    assert first["timestamp"]["sec"] * 10**9 + first["timestamp"]["nsec"] == msgs["/left/ee_pose"][5][2]
    assert [m[3]["data"] for m in msgs["/left/gripper"]] == left.gripper.tolist()
    assert len(msgs["/left/path"][0][3]["poses"]) == len(left)
    seen, problems = foxglove_problems(path)  # every message, against Foxglove's own schemas
    assert problems == [] and seen == {"foxglove.PoseInFrame", "foxglove.PosesInFrame", "foxglove.SceneUpdate"}
    cubes = [e["cubes"][0] for e in msgs["/scene/objects"][0][3]["entities"]]
    assert [c["size"]["x"] for c in cubes] == [o.size[0] for o in rec.objects]
    header = msgs["/lfd/recording"][0][3]
    assert (
        header["teacher"] == rec.teacher and header["lfd_version"] == lfd.__version__ and header["schema_version"] == 1
    )
    for topic, schema in expect.items():
        if schema.startswith("foxglove."):
            for _, _, _, message in msgs[topic][:3]:
                assert conforms(message, schema_of(path, schema)) == []


def test_meta_that_is_not_json_is_refused(tmp_path):
    rec = make_recording(4)
    bad = Recording(arms=rec.arms, name="bad-meta", meta={"array": np.zeros(3)})
    with pytest.raises(DataError, match=r"'bad-meta' has a meta that is not JSON-serialisable.*Convert arrays"):
        save_recording(bad, tmp_path / "bad.mcap")


def test_non_finite_values_are_refused_when_writing_and_leave_no_file(tmp_path):
    rec = make_recording(4, n=20)
    pose = np.array(rec.arms["left"].pose)
    pose[4, 0] = np.inf
    left = ArmStream(rec.arms["left"].t, pose, rec.arms["left"].gripper)
    bad = Recording(arms={**rec.arms, "left": left}, name="spiky")
    with pytest.raises(
        DataError,
        match=r"'spiky' cannot be written: its 'arms/left/pose' has a non-finite value \(NaN or inf\) at index "
        r"\[4, 0\].*received inf",
    ):
        save_recording(bad, tmp_path / "spiky.mcap")
    assert not (tmp_path / "spiky.mcap").exists()
    with pytest.raises(DataError, match=r"'nan-meta' has a meta that is not JSON-serialisable"):
        save_recording(Recording(arms=rec.arms, name="nan-meta", meta={"x": float("nan")}), tmp_path / "m.mcap")
    assert list(tmp_path.iterdir()) == []


def test_save_never_overwrites(tmp_path):
    path = save_recording(make_recording(5), tmp_path / "x.mcap")
    with pytest.raises(FileExistsError):
        save_recording(make_recording(6), path)
    assert read_recording(path).teacher == "teacher-5"


def test_flipped_bytes_in_an_array_are_detected(tmp_path):
    path = saved_recording(tmp_path)
    data = bytearray(path.read_bytes())
    blob = npy_bytes(make_recording(7, n=200).arms["left"].pose)
    at = bytes(data).find(blob)
    assert at > 0
    data[at + len(blob) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(
        DataError,
        match=r"take\.mcap' \(recording 'demo'\): the array 'arms/left/pose\.npy' is corrupt: its SHA-256 does not "
        r"match.*Re-copy",
    ):
        read_recording(path)


def test_an_mcap_file_that_is_not_an_lfd_recording(tmp_path):
    path = tmp_path / "other.mcap"
    with open(path, "wb") as f:
        w = JsonMcapWriter(f)
        w.write("/camera/info", "lfd.Json", 1.0, {"fps": 30})
        w.finish()
    with pytest.raises(DataError, match=r"other\.mcap' is not an lfd recording.*\['/camera/info'\]"):
        load_recordings(path)


def test_a_newer_schema_version_is_refused(tmp_path):
    path = tmp_path / "future.mcap"
    with open(path, "wb") as f:
        w = JsonMcapWriter(f)
        w.attach(MANIFEST, json.dumps({"schema_version": 99}).encode())
        w.finish()
    with pytest.raises(DataError, match=r"has schema version 99: expected at most 1.*Upgrade lfd"):
        read_recording(path)


def test_missing_path(tmp_path):
    with pytest.raises(DataError, match=r"does not exist\. Check the path"):
        load_recordings(tmp_path / "nowhere")


def test_other_files_go_to_the_files_source(tmp_path, monkeypatch):
    from lfd import plugins

    seen = []

    class FakeFiles:
        def load(self):
            return [make_recording(20)]

    monkeypatch.setattr(plugins, "available", lambda slot: ["files", "mcap"])
    monkeypatch.setattr(plugins, "create", lambda slot, name, **kw: seen.append((slot, name, kw)) or FakeFiles())
    (tmp_path / "demo.csv").write_text("t,x\n")
    assert recordings_equal(load_recordings(tmp_path / "demo.csv"), [make_recording(20)])
    assert recordings_equal(load_recordings(tmp_path), [make_recording(20)])  # a folder without .mcap files
    assert seen == [
        ("source", "files", {"path": str(tmp_path / "demo.csv")}),
        ("source", "files", {"path": str(tmp_path)}),
    ]


def test_without_the_files_source_the_error_says_so(tmp_path, monkeypatch):
    from lfd import plugins

    monkeypatch.setattr(plugins, "available", lambda slot: ["mcap", "sim"])
    (tmp_path / "demo.npy").write_bytes(b"")
    with pytest.raises(
        PluginError,
        match=r"demo\.npy': it is not an MCAP file, and the 'files' source .* "
        r"received \['mcap', 'sim'\]",
    ):
        load_recordings(tmp_path / "demo.npy")


def test_a_recording_file_is_dated_when_the_recording_was_made(tmp_path):
    """meta["recorded_at_ns"] (the simulated teachers', a ROS 2 bag's first wall-clock stamp) dates every time."""
    from mcap.reader import make_reader

    rec = make_recording(5, t0=2.0)
    start = 1_750_000_000_123_456_789  # 2025-06-15, exact to the nanosecond
    rec = Recording(
        arms=rec.arms, objects=rec.objects, teacher=rec.teacher, name=rec.name, meta={"recorded_at_ns": start}
    )
    path = save_recording(rec, tmp_path / "dated.mcap")
    assert read_recording(path).meta == {"recorded_at_ns": start}  # read back exactly, as every meta
    msgs = read_messages(path)
    left = rec.arms["left"]
    assert [m[2] for m in msgs["/left/ee_pose"]] == [start + round(t * 1e9) for t in left.t]
    for _, _, log_time, message in msgs["/left/ee_pose"] + msgs["/scene/objects"] + msgs["/left/path"]:
        stamps = [message["timestamp"]] if "timestamp" in message else [e["timestamp"] for e in message["entities"]]
        assert {s["sec"] * 10**9 + s["nsec"] for s in stamps} == {log_time}
    assert msgs["/lfd/recording"][0][3]["recorded_at_ns"] == start
    assert msgs["/lfd/recording"][0][3]["dated_by"] == "recording"
    with open(path, "rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        attachments = list(reader.iter_attachments())
    assert stats.message_start_time == start + round(min(s.t[0] for s in rec.arms.values()) * 1e9)
    assert {a.log_time for a in attachments} == {start}


def test_a_recording_without_a_date_is_dated_when_it_is_imported(tmp_path):
    import time

    before = time.time_ns()
    path = save_recording(make_recording(6), tmp_path / "imported.mcap")
    after = time.time_ns()
    header = read_messages(path)["/lfd/recording"][0][3]
    assert before <= header["recorded_at_ns"] <= after and header["dated_by"] == "import"
    assert min(m[2] for m in read_messages(path)["/left/ee_pose"]) >= before  # not 1970


@pytest.mark.parametrize("bad", ["2025-06-15", 1.75e18, True, -1, 2**70])
def test_a_date_lfd_cannot_use_is_refused(tmp_path, bad):
    rec = make_recording(7)
    rec = Recording(arms=rec.arms, name="odd-date", meta={"recorded_at_ns": bad})
    with pytest.raises(
        DataError,
        match=r"'odd-date' has a meta\['recorded_at_ns'\] lfd cannot date it by: expected the Unix time of its t = 0 "
        r"in integer nanoseconds .*received .*Set it to an int such as time\.time_ns\(\)",
    ):
        save_recording(rec, tmp_path / "odd.mcap")
    assert not (tmp_path / "odd.mcap").exists()
