"""A recording file carries the recording robot's URDF: on ``/robot_description`` and as a digest-listed attachment."""

from __future__ import annotations

import dataclasses
import json

import pytest

from lfd.errors import DataError
from lfd.io.mcap import scan
from lfd.io.mcap_records import messages
from lfd.io.recordings import MANIFEST, URDF, read_recording, recordings_equal, save_recording
from tests.io.helpers import make_recording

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


def test_the_simulated_teachers_record_the_cells_urdf(tmp_path):
    pytest.importorskip("pybullet", reason="the simulated teachers need pybullet")
    import lfd

    [rec] = lfd.create("source", "sim", n_teachers=1, seed=0).load(seed=0)
    assert rec.robot_description.startswith("<robot") and 'name="left_shoulder_link"' in rec.robot_description
    back = read_recording(save_recording(rec, tmp_path / "sim.mcap"))
    assert back.robot_description == rec.robot_description
