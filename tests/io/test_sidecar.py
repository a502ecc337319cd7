"""Objects sidecar files (lfd.io.sidecar): bounded to read, and every object checked, naming file and object."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd.errors import DataError
from lfd.io.sidecar import MAX_OBJECTS, SIDECAR_MAX_BYTES, read_objects
from tests.io.test_bounded import billion_laughs

CUP = "{name: cup, position: [0.55, 0.1, 0.8], size: [0.08, 0.08, 0.12]}"


def sidecar(tmp_path, *objects: str, name: str = "demo.objects.yaml"):
    path = tmp_path / name
    path.write_text("objects:\n" + "".join(f"  - {o}\n" for o in objects))
    return path


def test_a_good_sidecar_is_read_with_its_quaternions_made_unit(tmp_path):
    path = sidecar(
        tmp_path, CUP, "{name: bowl, pose: [0.6, -0.2, 0.78, 0, 0, 0.7071, 0.7071], size: [0.16, 0.16, 0.06]}"
    )
    cup, bowl = read_objects(path)
    assert (cup.name, bowl.name) == ("cup", "bowl")
    np.testing.assert_allclose(np.linalg.norm(bowl.pose[3:]), 1.0, atol=1e-12)
    np.testing.assert_allclose(bowl.pose[5:], [np.sqrt(0.5)] * 2, atol=1e-12)


def test_an_alias_bomb_in_a_sidecar_is_refused(tmp_path):
    path = tmp_path / "objects.yaml"
    path.write_text(billion_laughs() + "objects: [*i]\n")
    with pytest.raises(DataError, match=r"Objects file '.*objects\.yaml' is refused: it stands for more than"):
        read_objects(path)


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_a_sidecar_of_100000_objects_is_refused_by_its_size(tmp_path, suffix):
    items = [{"name": f"o{k}", "position": [0.5, 0.1, 0.8], "size": [0.1, 0.1, 0.1]} for k in range(100_000)]
    path = tmp_path / f"objects{suffix}"
    path.write_text(json.dumps({"objects": items}))  # JSON is YAML too
    with pytest.raises(
        DataError, match=rf"Objects file '.*' is too large: expected at most {SIDECAR_MAX_BYTES} bytes \(SIDECAR_MAX"
    ):
        read_objects(path)


def test_more_objects_than_a_camera_sees_are_refused(tmp_path):
    path = tmp_path / "objects.json"
    items = [{"name": f"o{k}", "position": [0, 0, 0], "size": [1, 1, 1]} for k in range(MAX_OBJECTS + 1)]
    path.write_text(json.dumps(items))
    with pytest.raises(DataError, match=rf"lists {MAX_OBJECTS + 1} objects: expected at most {MAX_OBJECTS} \(MAX_OB"):
        read_objects(path)
    path.write_text(json.dumps(items[:MAX_OBJECTS]))
    assert len(read_objects(path)) == MAX_OBJECTS


@pytest.mark.parametrize(
    ("obj", "pattern"),
    [
        ("{name: cup, pose: [.nan, 0, 0.8, 0, 0, 0, 1], size: [0.1, 0.1, 0.1]}", r"has a pose that is not finite"),
        ("{name: cup, position: [0.5, .inf, 0.8], size: [0.1, 0.1, 0.1]}", r"has a pose that is not finite"),
        ("{name: cup, position: [0.5, 0, 0.8], yaw_deg: .inf, size: [0.1, 0.1, 0.1]}", r"yaw_deg is inf, not a finite"),
        (
            "{name: cup, pose: [0.5, 0, 0.8, 0, 0, 0, 0], size: [0.1, 0.1, 0.1]}",
            r"has a broken quaternion: expected a unit quaternion .* received \[0\.0, 0\.0, 0\.0, 0\.0\] of norm 0",
        ),
        ("{name: cup, pose: [0.5, 0, 0.8, 0, 0, 0, 2], size: [0.1, 0.1, 0.1]}", r"broken quaternion.* of norm 2"),
        (
            "{name: cup, position: [0.5, 0, 0.8], size: [0.1, -0.1, 0.1]}",
            r"has a bad size: expected three finite sizes above 0 \(metres\), received \[0\.1, -0\.1, 0\.1\]",
        ),
        ("{name: cup, position: [0.5, 0, 0.8], size: [0.1, 0, 0.1]}", r"has a bad size"),
        ("{name: cup, position: [0.5, 0, 0.8], size: [0.1, .nan, 0.1]}", r"has a bad size"),
        ("{name: cup, position: [0.5, 0, 0.8], size: [0.1, 0.1]}", r"size.*shape"),
        ("{name: [a, b], position: [0.5, 0, 0.8], size: [0.1, 0.1, 0.1]}", r"its name is .*: expected a non-empty"),
    ],
)
def test_a_broken_object_is_refused_naming_file_and_object(tmp_path, obj, pattern):
    path = sidecar(tmp_path, CUP.replace("cup", "plate"), obj)
    with pytest.raises(DataError, match=r"Objects file '.*demo\.objects\.yaml', object 1.*" + pattern):
        read_objects(path)


@pytest.mark.parametrize("text", [b"objects: [{name: caf\xe9}]\n", b"objects: [" + b"9" * 5000 + b"]\n"])
def test_a_sidecar_that_is_not_utf8_or_holds_a_huge_integer_is_refused(tmp_path, text):
    path = tmp_path / "objects.yaml"
    path.write_bytes(text)
    with pytest.raises(DataError, match=r"Objects file '.*objects\.yaml' is (not UTF-8 text|refused: .*5000 digits)"):
        read_objects(path)
