"""The pybullet cell, for real: resting boxes, IK-driven arms, vacuum grippers, rendering, errors."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import ParameterError, StageUnavailableError
from lfd.types import ObjectObservation
from lfd_pybullet import robots
from lfd_pybullet.layout import TOOL_DOWN
from lfd_pybullet.world import GRASP_DISTANCE_M, World


@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


def drive(world, arm, target_xyz, seconds=1.0, rate=125, substeps=2):
    """Move ``arm``'s tool tip (tool down) to ``target_xyz`` on a minimum-jerk profile."""
    start = world.ee_pose(arm)[:3]
    n = int(seconds * rate)
    for i in range(1, n + 1):
        s = i / n
        s = 10 * s**3 - 15 * s**4 + 6 * s**5
        world.move_ee(arm, np.r_[start + (np.asarray(target_xyz) - start) * s, TOOL_DOWN], steps=substeps)
    world.step(25)
    return world.ee_pose(arm)


def top_of(world, name):
    pose = world.object_poses()[name]
    return pose[:3] + [0, 0, world._sizes[name][2] / 2]


def test_boxes_rest_on_the_table_and_arms_start_at_home(world):
    world.reset()
    before = world.object_poses()
    world.step(125)  # half a second more: nothing moves by itself
    after = world.object_poses()
    for spec in world.layout.objects:
        assert before[spec.name][2] == pytest.approx(world.layout.table_height + spec.size[2] / 2, abs=1e-3)
        assert np.abs(after[spec.name] - before[spec.name]).max() < 1e-4
        assert np.linalg.norm(before[spec.name][:2] - spec.position) < 1e-3
    for arm in ("left", "right"):
        assert np.allclose(world.ee_pose(arm), world.home_pose(arm), atol=2e-3)
        assert world.joints(arm).shape == (world.n_joints,) == (6,)
        assert not world.gripper(arm) and world.held(arm) is None
    assert world.robot.name == "ur10"


def test_move_ee_follows_the_target_through_ik_and_physics(world):
    world.reset()
    target = np.array([0.55, 0.35, 1.0])
    reached = drive(world, "left", target)
    assert np.linalg.norm(reached[:3] - target) < 2e-3
    assert abs(abs(np.dot(reached[3:], TOOL_DOWN)) - 1) < 1e-3
    assert np.allclose(world.ee_pose("right"), world.home_pose("right"), atol=2e-3)  # the other arm holds


def test_vacuum_holds_a_box_only_on_contact_and_drops_it_when_released(world):
    world.reset()
    above = top_of(world, "A") + [0, 0, 0.05]
    drive(world, "left", above)
    assert world.set_gripper("left", True) is False  # 5 cm above: nothing to hold
    assert world.gripper("left") and world.held("left") is None
    world.set_gripper("left", False)
    drive(world, "left", top_of(world, "A") + [0, 0, 0.001], seconds=0.6)
    assert world.set_gripper("left", True) is True and world.held("left") == "A"
    lifted = drive(world, "left", above + [0, 0, 0.1])
    box = world.object_poses()["A"]
    assert box[2] == pytest.approx(lifted[2] - 0.03, abs=3e-3)  # carried under the cup
    world.set_gripper("left", False)
    assert world.held("left") is None
    height = box[2]
    world.step(5)
    assert world.object_poses()["A"][2] < height - 1e-3  # falling under gravity
    world.step(250)
    rest = world.object_poses()["A"]
    assert rest[2] == pytest.approx(world.layout.table_height + 0.03, abs=2e-3)


def test_an_armed_vacuum_seals_when_it_reaches_a_box(world):
    world.reset()
    drive(world, "right", top_of(world, "B") + [0, 0, 0.05])
    assert world.set_gripper("right", True) is False
    drive(world, "right", top_of(world, "B") + [0, 0, GRASP_DISTANCE_M / 3], seconds=0.6)
    assert world.held("right") == "B"


def test_reset_restores_the_start_exactly(world):
    world.reset()
    start = world.object_poses()
    drive(world, "left", top_of(world, "A") + [0, 0, 0.001], seconds=0.6)
    world.set_gripper("left", True)
    drive(world, "left", [0.6, 0.2, 1.0])
    world.reset()
    assert world.held("left") is None and not world.gripper("left")
    assert all(np.array_equal(start[n], p) for n, p in world.object_poses().items())
    assert world.time == 0.0


def test_reset_with_perceived_objects_resizes_and_stands_them_on_the_table(world):
    tilted = np.r_[0.7, 0.2, 0.9, 0.0, 0.05, 0.0, 1.0]
    tilted[3:] /= np.linalg.norm(tilted[3:])
    scene = (
        ObjectObservation("A", tilted, [0.05, 0.05, 0.08]),
        ObjectObservation("C", [0.75, 0.0, 0.78, 0, 0, 0, 1], [0.12, 0.12, 0.06]),
    )
    world.reset(scene)
    poses = world.object_poses()
    assert set(poses) == {"A", "C"}
    assert poses["A"][2] == pytest.approx(world.layout.table_height + 0.04, abs=2e-3)
    assert abs(poses["A"][3]) < 1e-3 and abs(poses["A"][4]) < 1e-3  # flat, not tilted
    assert [o.size.tolist() for o in world.objects() if o.name == "A"] == [[0.05, 0.05, 0.08]]
    world.reset()  # back to the layout's boxes
    assert set(world.object_poses()) == {"A", "B", "C"}
    assert world.checks()[0]["C_in_place"] and not world.checks()[0]["A_on_C"]


def test_render_gives_a_picture_headless(world):
    world.reset()
    image = world.render(96, 64)
    assert image.shape == (64, 96, 3) and image.dtype == np.uint8
    assert image.std() > 10  # a scene, not a blank frame


def test_gui_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    with pytest.raises(StageUnavailableError, match=r"GUI was requested \(gui=true\) but no display.*gui=false"):
        World(gui=True)


def test_unknown_robot_is_a_parameter_error():
    with pytest.raises(ParameterError, match=r"'robot' parameter of World must be one of .*'ur10'.*Got 'ur11'"):
        World(robot="ur11")


def test_ur10_falls_back_to_kuka_without_example_robot_data(monkeypatch):
    monkeypatch.setattr(robots, "example_robot_data_share", lambda: None)
    with pytest.warns(RuntimeWarning, match=r"example-robot-data.*falling back to robot='kuka_iiwa'"):
        w = World(robot="ur10")
    try:
        assert w.robot.name == "kuka_iiwa" and w.n_joints == 7
        top = top_of(w, "A")
        drive(w, "left", top + [0, 0, 0.05])
        drive(w, "left", top + [0, 0, 0.001], seconds=0.6)
        assert w.set_gripper("left", True) and w.held("left") == "A"
    finally:
        w.close()


def test_example_robot_data_ships_the_ur10():
    share = robots.example_robot_data_share()
    if share is None:
        pytest.skip("example-robot-data is not installed (robot=ur10 falls back to kuka_iiwa)")
    model = robots.robot_model("ur10")
    assert "package://" not in model.urdf_text and "vacuum_tip" in model.urdf_text
    assert (share / "robots/ur_description/meshes/ur10/collision/forearm.stl").is_file()


def test_vacuum_geometry_finds_the_face_that_looks_at_the_cup():
    from lfd.quaternion import from_axis_angle
    from lfd_pybullet.vacuum import box_under_tip, gap_to_face

    size = np.array([0.2, 0.1, 0.06])
    flat = np.r_[0.0, 0.0, 0.0, 0, 0, 0, 1]
    down = np.r_[0.05, 0.0, 0.034, TOOL_DOWN]  # 4 mm above the top face, off-centre
    assert gap_to_face(down, flat, size) == pytest.approx((0.004, True))
    on_side = np.r_[0.0, 0.0, 0.0, from_axis_angle([1, 0, 0], np.pi / 2)]  # the 0.1 m edge now points up
    gap, over = gap_to_face(np.r_[0.05, 0.0, 0.052, TOOL_DOWN], on_side, size)
    assert gap == pytest.approx(0.002) and over
    assert box_under_tip(down, {"X": (flat, size)}) == "X"
    assert box_under_tip(down, {"X": (flat, size)}, skip=["X"]) is None  # already held by the other arm
    assert box_under_tip(np.r_[0.2, 0.0, 0.034, TOOL_DOWN], {"X": (flat, size)}) is None  # beside the box
    assert box_under_tip(np.r_[0.0, 0.0, 0.04, TOOL_DOWN], {"X": (flat, size)}) is None  # 1 cm above
