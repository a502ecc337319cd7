"""A recording file carries the recording robot's URDF: on ``/robot_description`` and as a digest-listed attachment."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from lfd.errors import DataError
from lfd.io.mcap import scan
from lfd.io.mcap_records import messages
from lfd.io.recordings import MANIFEST, URDF, read_recording, recordings_equal, save_recording
from tests.io.helpers import conforms, make_recording, read_messages, schema_of

URDF_TEXT = '<robot name="cell"><link name="world"/><link name="left_base_link"/></robot>'


def test_the_urdf_is_read_back_exactly_and_shown_on_robot_description(tmp_path):
    rec = dataclasses.replace(make_recording(5, n=12), robot_description=URDF_TEXT)
    path = save_recording(rec, tmp_path / "rec.mcap")
    back = read_recording(path)
    assert back.robot_description == URDF_TEXT and recordings_equal([back], [rec])
    contents = scan(path)
    assert contents.topics["/robot_description"] == "std_msgs/String"
    assert contents.attachments[URDF] == URDF_TEXT.encode()
    [(_schema, _channel, message)] = messages(path, ["/robot_description"])
    assert json.loads(message.data) == {"data": URDF_TEXT}


def test_a_recording_without_a_robot_has_neither(tmp_path):
    path = save_recording(make_recording(6, n=12), tmp_path / "rec.mcap")
    assert read_recording(path).robot_description == ""
    assert "/robot_description" not in scan(path).topics and URDF not in scan(path).attachments


def test_a_changed_urdf_is_refused_by_its_digest(tmp_path):
    rec = dataclasses.replace(make_recording(7, n=12), robot_description=URDF_TEXT)
    path = save_recording(rec, tmp_path / "rec.mcap")
    data = path.read_bytes()
    at = data.rfind(b'<link name="left_base_link"/>')  # in the attachment (the message's copy is escaped JSON)
    assert at > 0
    path.write_bytes(data[:at] + b'<link name="evil_base_link"/>' + data[at + 29 :])
    with pytest.raises(DataError, match=rf"the attachment '{URDF}' is corrupt: .*listed in {MANIFEST}"):
        read_recording(path)


@pytest.mark.slow
def test_the_simulated_teachers_recordings_move_the_cells_robot_in_foxglove(tmp_path):
    """The URDF, and its joint transforms at most 30 Hz that put the tool link where the recorded tool was."""
    pytest.importorskip("pybullet", reason="the simulated teachers need pybullet")
    import lfd
    from lfd import geometry as geo

    [rec] = lfd.create("source", "sim", n_teachers=1, seed=0).load(seed=0)
    assert rec.robot_description.startswith("<robot") and 'name="left_shoulder_link"' in rec.robot_description
    path = save_recording(rec, tmp_path / "sim.mcap")
    assert read_recording(path).robot_description == rec.robot_description
    topics = read_messages(path)
    schema = schema_of(path, "foxglove.FrameTransforms")
    for topic in ("/robot", "/left/robot", "/right/robot"):
        assert {m[0] for m in topics[topic]} == {"foxglove.FrameTransforms"}
        assert all(conforms(m[3], schema) == [] for m in topics[topic]), topic
    times = np.array([m[2] for m in topics["/left/robot"]])
    assert np.diff(times).min() >= 1e9 / 30 - 1e3  # at most 30 Hz (the teacher records at 125 Hz)
    assert len(times) >= rec.arms["left"].t[-1] * 20  # and not much fewer: every 5th sample at 125 Hz
    # world -> the left arm's links at the first sample: one link is where the recorded tool was
    frames = {"world": np.array([0, 0, 0, 0, 0, 0, 1.0])}
    steps = [tf for m in (topics["/robot"][0], topics["/left/robot"][0]) for tf in m[3]["transforms"]]
    local = {tf["child_frame_id"]: tf for tf in steps}

    def pose(link: str) -> np.ndarray:
        if link not in frames:
            tf = local[link]
            t, r = tf["translation"], tf["rotation"]
            child = np.array([t["x"], t["y"], t["z"], r["x"], r["y"], r["z"], r["w"]])
            frames[link] = geo.compose(pose(tf["parent_frame_id"]), child)
        return frames[link]

    tool = rec.arms["left"].pose[0]
    gaps = [np.linalg.norm(pose(link)[:3] - tool[:3]) for link in local if link.startswith("left_")]
    assert min(gaps) < 1e-4


def test_a_forged_urdf_that_is_not_text_is_refused(tmp_path):
    from tests.io import forge

    manifest, arrays = forge.parts(tmp_path)
    path = forge.write(tmp_path / "forged.mcap", manifest, {**arrays, URDF: b"\xff\xfe<robot/>"})  # digests recomputed
    with pytest.raises(DataError, match=rf"the attachment '{URDF}' is not UTF-8 text .*expected the robot's URDF"):
        read_recording(path)
