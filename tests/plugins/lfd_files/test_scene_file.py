"""scene=files (and lfd 0.1's name, scene=file): perceived objects from JSON or an lfd recording."""

import json

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.types import ArmStream, ObjectObservation, Recording


def _write(tmp_path, data):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(data))
    return path


def test_json_scene(tmp_path):
    path = _write(tmp_path, {"objects": [{"name": "A", "pose": [0.6, 0.3, 0.78, 0, 0, 0, 2.0], "size": [0.06] * 3}]})
    with pytest.raises(DataError, match="object 'A' has a broken pose"):
        lfd.create("scene", "files", path=str(path)).perceive()
    path = _write(tmp_path, [{"name": "A", "pose": [0.6, 0.3, 0.78, 0, 0, 0, 1.0], "size": [0.06] * 3}])
    (obj,) = lfd.create("scene", "files", path=str(path)).perceive()
    assert obj.name == "A" and np.allclose(obj.size, 0.06)


def test_json_scene_errors(tmp_path):
    with pytest.raises(DataError, match="does not exist: expected a JSON or MCAP file"):
        lfd.create("scene", "files", path=str(tmp_path / "missing.json")).perceive()
    with pytest.raises(DataError, match="lists no objects"):
        lfd.create("scene", "files", path=str(_write(tmp_path, {"objects": []}))).perceive()
    with pytest.raises(DataError, match="object 0 is not understood"):
        lfd.create("scene", "files", path=str(_write(tmp_path, [{"name": "A"}]))).perceive()
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(DataError, match=r"Scene file '.*bad\.json' is not valid JSON: .*line 1, column 2"):
        lfd.create("scene", "files", path=str(bad)).perceive()


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ('{"objects": ' + "[" * 100_000 + "]" * 100_000 + "}", r"is refused: it nests deeper than 100 levels"),
        ('{"objects": [' + "9" * 5000 + "]}", r"is refused: it holds an integer of 5000 digits"),
        ('{"objects": []}' + " " * (1 << 20), r"is too large: expected at most 1048576 bytes"),
    ],
    ids=["100000 deep", "5000 digits", "over 1 MiB"],
)
def test_a_hostile_json_scene_is_refused_naming_the_file(tmp_path, text, pattern):
    path = tmp_path / "scene.json"
    path.write_text(text)
    with pytest.raises(DataError, match=r"Scene file '.*scene\.json' " + pattern + r".*Expected a file like"):
        lfd.create("scene", "files", path=str(path)).perceive()


def test_mcap_scene_from_a_recording(tmp_path):
    from lfd.io.recordings import save_recording

    pose = np.tile([0.0, 0, 0, 0, 0, 0, 1], (5, 1))
    obj = ObjectObservation("C", [0.75, 0, 0.78, 0, 0, 0, 1], [0.12, 0.12, 0.06])
    rec = Recording(arms={"left": ArmStream(np.arange(5.0), pose)}, objects=(obj,), name="r")
    path = save_recording(rec, tmp_path / "r.mcap")
    (got,) = lfd.create("scene", "files", path=str(path)).perceive()
    assert got.name == "C" and np.array_equal(got.pose, obj.pose)


GOOD_POSE = [0.65, 0.3, 0.78, 0, 0, 0, 1]


@pytest.mark.parametrize(
    ("obj", "pattern"),
    [
        ({"name": "A", "pose": GOOD_POSE, "size": [0.06, -0.06, 0.06]}, r"object .A. has a broken size: expected 3"),
        ({"name": "A", "pose": GOOD_POSE, "size": [0.06, 0.06, "nan"]}, r"object 'A' has a broken size"),
        ({"name": "A", "pose": GOOD_POSE, "size": [0.06, 0.06]}, r"object 'A' has a broken size"),
        ({"name": "A", "pose": GOOD_POSE, "size": 0}, r"object 'A' has a broken size"),
        ({"name": "A", "pose": ["x", 0, 0, 0, 0, 0, 1], "size": [0.1, 0.1, 0.1]}, r"object 'A' has a broken pose"),
        ({"name": "A", "pose": [[0.6], 0, 0, 0, 0, 0, 1], "size": [0.1, 0.1, 0.1]}, r"object 'A' has a broken pose"),
        ({"name": ["A"], "pose": GOOD_POSE, "size": [0.1, 0.1, 0.1]}, r"object 0 is not understood: .*name \(text\)"),
    ],
)
def test_a_scene_object_with_a_bad_size_pose_or_name_is_refused(tmp_path, obj, pattern):
    with pytest.raises(DataError, match=r"Scene file scene\.json: " + pattern):
        lfd.create("scene", "files", path=str(_write(tmp_path, {"objects": [obj]}))).perceive()


def test_lfd_0_1_s_name_reads_the_same_scene_and_warns(tmp_path):
    path = _write(tmp_path, [{"name": "A", "pose": [0.6, 0.3, 0.78, 0, 0, 0, 1.0], "size": [0.06] * 3}])
    with pytest.warns(DeprecationWarning, match=r"scene=file is deprecated .* removed in lfd 0\.3\.0: use scene=files"):
        (old,) = lfd.create("scene", "file", path=str(path)).perceive()
    (new,) = lfd.create("scene", "files", path=str(path)).perceive()
    assert old.name == new.name and np.array_equal(old.pose, new.pose) and np.array_equal(old.size, new.size)
