"""ROS 2 bags as every release writes them: sqlite3 storage (.db3), incomplete bags in a folder, loose split names."""

from __future__ import annotations

import logging
import shutil
import sqlite3

import numpy as np
import pytest
import yaml

import lfd
from lfd.errors import DataError
from tests.plugins.lfd_mcap.rosbag import DEMO_SOURCE, Messages, demonstration, write_bag

pytest.importorskip("rosbags", reason="the rosbags package (the test extra) writes the bags")


@pytest.fixture(scope="module")
def m() -> Messages:
    return Messages()


@pytest.fixture(scope="module")
def demo(synth):
    return synth.recording(seed=3)


def source(path, **params):
    return lfd.create("source", "mcap", path=str(path), **{**DEMO_SOURCE, **params})


def test_a_sqlite3_bag_reads_as_the_mcap_bag_of_the_same_messages(tmp_path, m, demo):
    messages = demonstration(demo, m)
    db3 = write_bag(tmp_path / "db3" / "demo", messages, m, storage="sqlite3")
    assert (
        yaml.safe_load((db3 / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["storage_identifier"]
        == "sqlite3"
    )
    (a,) = source(db3).load()
    (b,) = source(write_bag(tmp_path / "mcap" / "demo", messages, m)).load()
    assert a.name == b.name == "demo" and a.meta["files"][0].endswith("demo.db3")
    for arm in ("left", "right"):  # the same CDR bytes, decoded by rosbags and by mcap-ros2-support
        np.testing.assert_array_equal(a.arms[arm].t, b.arms[arm].t)
        np.testing.assert_array_equal(a.arms[arm].pose, b.arms[arm].pose)
        np.testing.assert_array_equal(a.arms[arm].gripper, b.arms[arm].gripper)
    assert [(o.name, o.pose.tolist()) for o in a.objects] == [(o.name, o.pose.tolist()) for o in b.objects]


def test_a_humble_db3_without_message_definitions_and_a_split_db3_bag_are_read(tmp_path, m, demo):
    messages = demonstration(demo, m)
    bag = write_bag(tmp_path / "demo", messages, m, parts=2, storage="sqlite3")
    for f in bag.glob("*.db3"):  # as Humble writes it: schema 3, no message_definitions table
        with sqlite3.connect(f) as db:
            db.execute("DROP TABLE message_definitions")
            db.execute("UPDATE schema SET schema_version = 3")
    (rec,) = source(bag).load()
    assert len(rec.meta["files"]) == 2
    (whole,) = source(write_bag(tmp_path / "whole" / "demo", messages, m)).load()
    np.testing.assert_array_equal(rec.arms["right"].pose, whole.arms["right"].pose)


@pytest.mark.slow  # numba compiles DTW (about 13 s)
def test_sqlite3_and_mcap_bags_of_the_same_demonstrations_learn_the_same_task(tmp_path, m, synth):
    from lfd.learning.arms import LearningStages, learn_arms

    for seed in (1, 2, 3):
        messages = demonstration(synth.recording(seed=seed), m)
        write_bag(tmp_path / "mcap" / f"demo_{seed}", messages, m)
        write_bag(tmp_path / "db3" / f"demo_{seed}", messages, m, storage="sqlite3")
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper"),
        lfd.create("gmm", "numpy", n_components=5, random_state=0),
    )
    from_mcap = learn_arms(source(tmp_path / "mcap").load(), stages, 100)
    from_db3 = learn_arms(source(tmp_path / "db3").load(), stages, 100)
    for arm in ("left", "right"):
        a, b = from_db3[arm], from_mcap[arm]
        assert a.selection.reference == b.selection.reference
        assert list(a.selection.partners) == list(b.selection.partners)
        np.testing.assert_allclose(a.trajectory.pose, b.trajectory.pose, atol=1e-9, rtol=0)
        np.testing.assert_allclose(a.rmse_position_m, b.rmse_position_m, atol=1e-9)


def test_a_damaged_db3_file_is_a_clear_error(tmp_path, m, demo):
    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, storage="sqlite3")
    db3 = bag / "demo.db3"
    db3.write_bytes(db3.read_bytes()[:2048])  # cut off while copied
    with pytest.raises(DataError, match=r"demo\.db3' \(sqlite3 storage\) cannot be read: expected a rosbag2 SQLite"):
        source(bag).load()
    bag = write_bag(tmp_path / "nulls" / "demo", demonstration(demo, m), m, storage="sqlite3")
    with sqlite3.connect(bag / "demo.db3") as db:  # a valid database, damaged rows
        db.execute("UPDATE topics SET type = 7 WHERE name = '/left/ee_pose'")
    with pytest.raises(DataError, match=r"topic '/left/ee_pose' \(source.left.pose_topic\) has the type 7"):
        source(bag).load()
    with sqlite3.connect(bag / "demo.db3") as db:
        db.execute("UPDATE topics SET type = 'geometry_msgs/msg/PoseStamped' WHERE name = '/left/ee_pose'")
        db.execute("UPDATE messages SET data = x'00010000dead' WHERE id = 40")
    with pytest.raises(DataError, match=r"demo.db3': the message on topic '.*' at log time \d+ ns cannot be decoded"):
        source(bag).load()
    db3.write_bytes(b"not a database at all" * 100)
    with pytest.raises(DataError, match=r"\(sqlite3 storage\) cannot be read.*Re-copy the file"):
        source(db3.parent).load()


def test_a_db3_topic_of_a_type_lfd_does_not_read_is_named(tmp_path, m, demo):
    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, storage="sqlite3")
    with sqlite3.connect(bag / "demo.db3") as db:
        db.execute("DELETE FROM message_definitions WHERE topic_type = 'vision_msgs/msg/Detection3DArray'")
        db.execute("UPDATE topics SET type = 'acme_msgs/msg/Boxes' WHERE name = '/objects'")
    with pytest.raises(DataError, match=r"'/objects' .*has the type acme_msgs/msg/Boxes"):
        source(bag).load()


def test_a_compressed_or_unknown_storage_bag_is_refused_with_the_fix(tmp_path, m, demo):
    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, storage="sqlite3")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info.update(compression_format="zstd", compression_mode="MESSAGE")
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(DataError, match=r"is compressed \(compression_format 'zstd'.*ros2 bag convert"):
        source(bag).load()
    info.update(compression_format="", storage_identifier="hdf5")
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(DataError, match=r"names the storage 'hdf5': expected one of \['mcap', 'sqlite3'\]"):
        source(bag).load()


def test_one_incomplete_bag_in_a_folder_is_reported_and_skipped(tmp_path, m, synth, caplog):
    for seed in (1, 2, 3):
        write_bag(tmp_path / f"demo_{seed}", demonstration(synth.recording(seed=seed), m), m, parts=2)
    (tmp_path / "demo_2" / "demo_2_1.mcap").unlink()  # an incomplete copy: metadata.yaml lists a missing file
    src = source(tmp_path)
    with caplog.at_level(logging.WARNING, logger="lfd.store"):
        recs = src.load()
    assert [r.name for r in recs] == ["demo_1", "demo_3"]
    ((path, why),) = src.skipped_
    assert path.name == "demo_2" and "lists ['demo_2_1.mcap'], which are not in the folder" in why
    assert "Skipped the recording file" in caplog.text and "demo_2" in caplog.text
    with pytest.raises(DataError, match=r"lists \['demo_2_1.mcap'\], which are not in the folder"):
        source(tmp_path / "demo_2").load()  # named by path itself: never skipped


def test_an_unfinished_recording_in_a_folder_is_skipped(tmp_path, m, synth):
    for seed in (1, 2):
        write_bag(tmp_path / f"demo_{seed}", demonstration(synth.recording(seed=seed), m), m)
    killed = write_bag(tmp_path / "demo_3", demonstration(synth.recording(seed=3), m), m)
    (killed / "metadata.yaml").unlink()  # rosbag2 writes it last
    data = (killed / "demo_3.mcap").read_bytes()
    (killed / "demo_3.mcap").write_bytes(data[: len(data) // 2])
    src = source(tmp_path)
    assert [r.name for r in src.load()] == ["demo_1", "demo_2"]
    assert "truncated or corrupt" in src.skipped_[0][1]


def _loose(tmp_path, m, synth, gap_ns: int, names=("demo_1", "demo_2")):
    """Two demonstrations as loose files named like a split, the second ``gap_ns`` after the first ends."""
    recs = [synth.recording(seed=s) for s in (1, 2)]
    first = demonstration(recs[0], m)
    end = max(x[2] for x in first)
    second = demonstration(recs[1], m, offset_ns=end + gap_ns)
    for name, messages in zip(names, (first, second)):
        bag = write_bag(tmp_path / ".tmp" / name, messages, m)
        shutil.move(str(bag / f"{name}.mcap"), tmp_path / f"{name}.mcap")
    shutil.rmtree(tmp_path / ".tmp")
    return recs


def test_loose_files_named_like_a_split_that_cannot_be_one_are_separate_recordings(tmp_path, m, synth, caplog):
    _loose(tmp_path, m, synth, gap_ns=180 * 10**9)  # demo_1.mcap, demo_2.mcap: minutes apart
    with caplog.at_level(logging.INFO, logger="lfd.mcap"):
        recs = source(tmp_path).load()
    assert [r.name for r in recs] == ["demo_1", "demo_2"]
    assert "named like the parts of one split bag 'demo' but are not one" in caplog.text
    assert "do not count from 0" in caplog.text and "2 separate recordings" in caplog.text


def test_loose_files_numbered_from_0_but_minutes_apart_are_separate_recordings(tmp_path, m, synth, caplog):
    _loose(tmp_path, m, synth, gap_ns=180 * 10**9, names=("demo_0", "demo_1"))
    with caplog.at_level(logging.INFO, logger="lfd.mcap"):
        recs = source(tmp_path).load()
    assert [r.name for r in recs] == ["demo_0", "demo_1"]
    assert "demo_1.mcap starts 180.000 s after demo_0.mcap ends" in caplog.text


def test_a_loose_db3_file_is_one_recording(tmp_path, m, demo):
    bag = write_bag(tmp_path / "x" / "take", demonstration(demo, m), m, storage="sqlite3")
    shutil.move(str(bag / "take.db3"), tmp_path / "take.db3")
    (rec,) = source(tmp_path / "take.db3").load()
    assert rec.name == "take" and rec.meta["files"] == [str(tmp_path / "take.db3")]


def test_a_db3_topic_of_another_serialisation_is_refused(tmp_path, m, demo):
    bag = write_bag(tmp_path / "json" / "demo", demonstration(demo, m), m, storage="sqlite3")
    with sqlite3.connect(bag / "demo.db3") as db:
        db.execute("UPDATE topics SET serialization_format = 'json' WHERE name = '/left/gripper'")
    with pytest.raises(DataError, match=r"topic '/left/gripper' is serialised as 'json': expected 'cdr'"):
        source(bag).load()


def test_without_rosbags_a_db3_bag_says_which_extra_to_install(tmp_path, m, demo, monkeypatch):
    import sys

    from lfd.errors import StageUnavailableError

    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, storage="sqlite3")
    monkeypatch.setitem(sys.modules, "rosbags.rosbag2.storage_sqlite3", None)
    with pytest.raises(StageUnavailableError, match=r"sqlite3 storage \(.db3\) needs the rosbags package.*lfd\[ros\]"):
        source(bag).load()


@pytest.mark.parametrize("key", ["relative_file_paths", "files"])
def test_a_file_listed_twice_in_metadata_yaml_is_refused_before_any_is_read(tmp_path, m, demo, key):
    bag = write_bag(tmp_path / "demo", demonstration(demo, m), m, parts=2)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    info[key] = [info[key][0]] * 500  # the fuzz case (5,000 times) took minutes: one file read again and again
    if key == "files":
        info["relative_file_paths"] = []
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(DataError, match=r"metadata.yaml lists \['demo_0.mcap'\] more than once: expected each file"):
        source(bag).load()


def test_damaged_db3_bytes_give_a_recording_or_an_lfd_error_and_nothing_else(tmp_path, m, demo):
    """Seeded damage (cut off, bytes changed, a block overwritten) of a .db3: 300 such cases gave 266 DataErrors
    and 34 recordings, never another exception; 30 of them here."""
    bag = write_bag(tmp_path / "orig" / "demo", demonstration(demo, m), m, storage="sqlite3")
    good = (bag / "demo.db3").read_bytes()
    rng = np.random.default_rng(0)
    for k in range(30):
        data = bytearray(good)
        if k % 3 == 0:
            data = data[: int(rng.integers(0, len(data)))]
        elif k % 3 == 1:
            for _ in range(int(rng.integers(1, 20))):
                data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
        else:
            a = int(rng.integers(0, len(data) - 64))
            data[a : a + 64] = bytes(rng.integers(0, 256, 64, dtype=np.uint8))
        (bag / "demo.db3").write_bytes(bytes(data))
        try:
            source(bag).load()
        except DataError as exc:
            assert "demo" in str(exc)
