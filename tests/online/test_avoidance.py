"""Obstacles: reading them, refusing overlaps, signed distances, and the path bent around them."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import DataError
from lfd.online.avoidance import avoid, clearance, signed_distance
from lfd.online.detour import detour, path_clearance
from lfd.online.matching import assign
from lfd.online.obstacles import check_obstacles, parse_obstacles
from lfd.online.reproduction import reproduce
from lfd.types import ObjectObservation

POST = {"name": "post", "position": [0.5, 0.0, 0.1], "size": [0.1, 0.1, 0.2], "yaw_deg": 0}


def post(x: float, y: float, z: float, size=(0.05, 0.05, 0.2), yaw_deg: float = 0.0) -> ObjectObservation:
    return parse_obstacles([{"name": "post", "position": [x, y, z], "size": list(size), "yaw_deg": yaw_deg}])[0]


def test_obstacles_are_read_as_boxes():
    (box,) = parse_obstacles([{**POST, "yaw_deg": 90}])
    assert box.name == "post" and box.size.tolist() == [0.1, 0.1, 0.2]
    np.testing.assert_allclose(box.pose, [0.5, 0.0, 0.1, 0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)])
    assert parse_obstacles(None) == () and parse_obstacles([]) == ()


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ({**POST, "size": [0.1, 0.0, 0.2]}, r"size must be three positive numbers.*received \[0.1, 0.0, 0.2\]"),
        ({**POST, "position": [0.5, 0.0]}, r"position must be three finite numbers.*received \[0.5, 0.0\]"),
        ({**POST, "position": "here"}, r"position must be three finite numbers.*received 'here'"),
        ({**POST, "colour": "red"}, r"unknown keys \['colour'\]: expected only \['name', 'position'"),
        ({**POST, "yaw_deg": "north"}, r"yaw_deg must be a number of degrees, received 'north'"),
        ("post", r"must be a mapping \{name, position, size, yaw_deg\}, received 'post'"),
    ],
)
def test_malformed_obstacles_are_refused_with_an_example(item, message):
    with pytest.raises(DataError, match=message):
        parse_obstacles([item])


def test_two_obstacles_of_one_name_are_refused():
    with pytest.raises(DataError, match=r"two obstacles are named 'post'.*Rename one"):
        parse_obstacles([POST, POST])


def test_an_obstacle_on_a_task_object_is_refused(assembly, synth):
    scene = synth.scene()
    objects = assign(assembly, scene, 0.01)
    a = objects["left_pick_1"]
    with pytest.raises(DataError, match=r"'post'.*overlaps the task's object\(s\) \['A'\].*left_pick_1"):
        check_obstacles([post(a.pose[0] + 0.03, a.pose[1], a.pose[2])], objects)
    check_obstacles([post(a.pose[0] + 0.2, a.pose[1], a.pose[2])], objects)  # clear of it: fine


def test_signed_distance_is_negative_inside_and_exact_outside():
    box = post(0.0, 0.0, 0.0, size=(0.2, 0.2, 0.2), yaw_deg=30)
    d, g = signed_distance(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], [0.0, 0.0, 0.05]]), box)
    np.testing.assert_allclose(d, [-0.1, 0.2, -0.05])
    np.testing.assert_allclose(g[1], [0.0, 0.0, 1.0], atol=1e-12)


def _straight(m: int = 200) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 4.0, m)
    pose = np.zeros((m, 7))
    pose[:, 0] = np.linspace(0.0, 1.0, m)
    pose[:, 2] = 0.15
    pose[:, 6] = 1.0
    return t, pose


def test_the_path_bends_around_an_obstacle_and_keeps_its_ends_and_action_points():
    t, pose = _straight()
    fixed = np.zeros(len(t), bool)
    fixed[20] = True  # an action point
    block = post(0.5, 0.0, 0.1, size=(0.1, 0.4, 0.2))
    assert clearance(pose, None, [block])[0].min() < 0
    out = avoid(pose, t, fixed, [block], clearance_m=0.05)
    assert out.feasible and out.moved and out.why == ""
    assert clearance(out.pose, None, [block])[0].min() >= 0.05 - 1e-3
    np.testing.assert_array_equal(out.pose[[0, 20, -1]], pose[[0, 20, -1]])
    assert np.abs(np.diff(out.pose[:, :3], 2, axis=0)).max() < 0.01  # smooth: no kinks
    assert out.max_deviation_m < 0.25  # over the top (0.2 + wrist + clearance), not far around
    np.testing.assert_array_equal(out.pose[:, 3:], pose[:, 3:])


def test_an_obstacle_at_an_action_point_leaves_no_way_around():
    t, pose = _straight()
    fixed = np.zeros(len(t), bool)
    fixed[100] = True
    out = avoid(pose, t, fixed, [post(0.5, 0.0, 0.1)], clearance_m=0.05)
    assert not out.feasible
    assert "next to an action point, which does not move" in out.why and "clearance_m = 0.050 m" in out.why


def test_a_path_that_must_go_far_is_refused_by_max_deviation():
    t, pose = _straight()
    out = avoid(pose, t, np.zeros(len(t), bool), [post(0.5, 0.0, 0.3, size=(0.1, 0.4, 0.6))], 0.05, max_deviation_m=0.1)
    assert not out.feasible and "more than max_deviation_m = 0.100 m" in out.why


def test_without_obstacles_nothing_moves():
    t, pose = _straight()
    out = avoid(pose, t, np.zeros(len(t), bool), [], 0.05)
    assert out.feasible and not out.moved and np.array_equal(out.pose, pose)


def test_the_carried_box_is_kept_clear_of_the_obstacles(assembly, synth):
    scene = synth.scene()
    rep = reproduce(assembly, assign(assembly, scene, 0.01))
    grip = np.flatnonzero(rep.gripper["left"])
    mid = rep.pose["left"][(grip[0] + grip[-1]) // 2]
    block = post(mid[0], mid[1], mid[2] - 0.12, size=(0.04, 0.04, 0.12))  # under the tool: the box hits it
    assert path_clearance(assembly, rep, "left", [block]).min() < 0
    bent, done = detour(assembly, rep, [block], 0.03)
    assert done["left"].feasible and path_clearance(assembly, bent, "left", [block]).min() >= 0.03 - 1e-3
    assert np.array_equal(bent.pose["right"], rep.pose["right"]) and not done["right"].moved
