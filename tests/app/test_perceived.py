"""online.perceived and online.perception.<object>.* (lfd/app/perceived.py) from a scene that knows the truth."""

from __future__ import annotations

import json

import numpy as np
import pytest

import lfd
from lfd.app.perceived import object_errors, perception_record, summary_keys
from lfd.quaternion import from_axis_angle
from lfd.types import ObjectObservation
from lfd_pybullet.layout import DEFAULT_OBJECTS


def _box(yaw_deg: float, size=(0.08, 0.08, 0.06), x: float = 0.6) -> ObjectObservation:
    return ObjectObservation("B", [x, 0.0, 0.78, *from_axis_angle([0, 0, 1.0], np.radians(yaw_deg))], size)


def test_yaw_error_is_taken_modulo_the_boxes_symmetry():
    assert object_errors(_box(89.0), _box(0.0))["yaw_error_deg"] == pytest.approx(1.0)  # square: a quarter turn
    long = (0.16, 0.06, 0.05)
    assert object_errors(_box(89.0, long), _box(0.0, long))["yaw_error_deg"] == pytest.approx(89.0)
    assert object_errors(_box(179.0, long), _box(0.0, long))["yaw_error_deg"] == pytest.approx(1.0)
    assert object_errors(_box(10.0), _box(0.0), yaw_defined=False)["yaw_error_deg"] is None
    errors = object_errors(_box(0.0, (0.081, 0.079, 0.062), x=0.603), _box(0.0))
    assert errors["position_error_m"] == pytest.approx(0.003) and errors["size_error_m"] == pytest.approx(0.002)


def test_a_camera_scene_gives_perceived_objects_and_their_errors():
    rgbd = {"name": "rgbd", "workspace": [[0.25, -0.75, 0.6], [1.2, 0.75, 1.3]], "objects": DEFAULT_OBJECTS}
    scene = lfd.create("scene", "sim", perception=rgbd, displacement_m=0.03, rotation_deg=20.0)
    seen = scene.perceive(seed=1)
    keys = summary_keys(perception_record(scene, seen, 1))
    json.dumps(keys, allow_nan=False)  # summary.json is strict JSON
    assert [p["name"] for p in keys["perceived"]] == ["A", "B", "C"]
    assert set(keys["perceived"][0]) == {"name", "position", "yaw_deg", "size"}
    for name, errors in keys["perception"].items():
        assert errors["position_error_m"] < 0.004 and errors["yaw_error_deg"] < 2.0, name
        assert errors["size_error_m"] < 0.004, name


def test_a_scene_without_truth_gives_only_the_perceived_objects():
    scene = lfd.create("scene", "sim")  # perception=truth: the simulator's boxes with its noise
    seen = scene.perceive(seed=0)
    keys = summary_keys(perception_record(scene, seen, 0))
    assert len(keys["perceived"]) == 3 and set(keys["perception"]) == {"A", "B", "C"}  # the sim knows its truth
    files = lfd.create("scene", "files", path="unused.json")
    record = perception_record(files, seen, 0)
    assert record["errors"] is None and "perception" not in summary_keys(record)
