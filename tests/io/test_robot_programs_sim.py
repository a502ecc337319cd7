"""The robot programs of the simulated cell's own previewed plan, read back and checked by the robot model.

The executor (pybullet, the UR10 of the paper) previews the synthetic assembly task once per module;
its joint plan becomes each arm's program. The bag is read back with rosbags and held against
joint_trajectory_controller's rules; the URScript programs (servoj at both controllers' rates, movel)
are parsed back line by line and their paths put through the robot model's forward kinematics: they
play the previewed plan within 1 mm. The approach from a start that sweeps through the table is found.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import lfd
from lfd.app.commands.export import demonstrated_scene
from lfd.io.export_ros2 import write_bag
from lfd.io.export_urscript import program, read_movel, read_servoj
from lfd.io.joint_program import JointLimits, build_program, check_limits
from tests.io.robot_programs import jtc_problems, read_trajectories
from tests.io.test_robot_programs import line_problems

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cell(assembly):
    ex = lfd.create("executor", "pybullet", render=False)
    scene = demonstrated_scene(assembly)
    report, plans = ex.joint_plan(assembly, scene)
    assert report.success, report.failed
    limits = {arm: JointLimits.of(ex.joint_limits(arm)) for arm in plans}
    starts = {arm: ex.home_joints(arm) for arm in plans}
    programs = build_program(plans, starts, limits, check_dt=(0.008, 0.002))
    yield ex, scene, plans, limits, starts, programs
    ex.close()


def distance_to_path(points: np.ndarray, path: np.ndarray, step: float = 5e-5) -> np.ndarray:
    """Each point's (k, 3) distance to the polyline ``path`` (m, 3), to within ``step / 2`` (m)."""
    from scipy.spatial import cKDTree

    pieces = [path[:1]]
    for a, b in itertools.pairwise(path):
        n = max(int(np.ceil(np.linalg.norm(b - a) / step)), 1)
        pieces.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return cKDTree(np.vstack(pieces)).query(points)[0]


def test_the_limits_are_the_ur10_s(cell):
    ex, *_ = cell
    info = ex.joint_limits("left")
    assert info["robot"] == "UR10" and info["names"][0] == "left_shoulder_pan_joint"
    np.testing.assert_allclose(info["velocity"], np.radians([120, 120, 180, 180, 180, 180]))
    np.testing.assert_allclose(info["upper"], np.pi)


def test_the_programs_are_within_the_limits_and_clear_of_the_cell(cell):
    ex, scene, plans, limits, starts, programs = cell
    for arm, prog in programs.items():
        peaks = check_limits("program", arm, prog.names, prog.t, prog.q, limits[arm])
        assert peaks["velocity_ratio"] <= 0.5 + 1e-9 and peaks["acceleration_ratio"] <= 0.5 + 1e-9
    shown = {arm: {"t": p.t, "q": p.q, "turn": p.turn, "reached": p.reached} for arm, p in programs.items()}
    boxes = {arm: plans[arm]["boxes_at_turn"] for arm in plans}
    assert set(boxes["right"]) == {"A", "B", "C"} and not np.allclose(boxes["right"]["A"], boxes["left"]["A"])
    assert ex.program_collisions(scene, shown, boxes) == []
    down = dict(starts, left=starts["left"] + np.array([0.0, 2.3, -2.42, 0.0, 0.0, 0.0]))  # the upper arm down
    bad = build_program(plans, down, limits)
    shown = {arm: {"t": p.t, "q": p.q, "turn": p.turn, "reached": p.reached} for arm, p in bad.items()}
    hits = ex.program_collisions(scene, shown, boxes)
    assert hits and hits[0] == {"t": 0.0, "arm": "left", "link": "upper_arm_link", "with": "the table"}


def test_the_bag_of_the_cell_s_plan_is_what_the_controller_accepts(tmp_path, assembly, cell):
    pytest.importorskip("rosbags", reason="rosbags (the test extra) reads the bag back")
    _, _, _, limits, starts, programs = cell
    back = read_trajectories(write_bag(assembly, tmp_path, programs, limits=limits))
    for arm, entry in back.items():
        assert jtc_problems(entry["trajectory"], programs[arm].names, starts[arm], limits[arm]) == []
        assert [g for _, g in entry["gripper"]] == [False, True, False]


def _tips(ex, arm, q):
    return ex.tip_poses(arm, q)[:, :3]


@pytest.mark.parametrize("controller", ["cb3", "e-series"])
def test_servoj_plays_the_previewed_plan_within_a_millimetre(assembly, cell, controller):
    ex, _, plans, _, _, programs = cell
    frames = ex.robot_frames("left")
    for arm in ("left", "right"):
        text = program(
            assembly, arm, frames["base"], frames["tcp"], programs[arm], motion="servoj", controller=controller
        )
        assert line_problems(text.replace(f"_{arm}()", "_left()").replace(f"_{arm}():", "_left():")) == []
        streamed = _tips(ex, arm, read_servoj(text))
        previewed = _tips(ex, arm, plans[arm]["q"])
        after = streamed[
            int(round((programs[arm].reached - programs[arm].turn) * (125 if controller == "cb3" else 500))) :
        ]
        assert distance_to_path(after, previewed).max() < 1e-3  # the stream lies on the previewed path
        assert distance_to_path(previewed, streamed).max() < 1e-3  # and leaves none of it out


def test_movel_plays_the_previewed_plan_within_a_millimetre(assembly, cell):
    ex, _, plans, limits, _, programs = cell
    for arm in ("left", "right"):
        frames = ex.robot_frames(arm)
        prog = programs[arm]
        text = program(
            assembly, arm, frames["base"], frames["tcp"], prog, ex.tip_poses(arm, prog.q), limits[arm], motion="movel"
        )
        assert line_problems(text.replace(f"_{arm}()", "_left()").replace(f"_{arm}():", "_left():")) == []
        waypoints = read_movel(text, frames["base"])[:, :3]
        previewed = _tips(ex, arm, plans[arm]["q"])
        assert distance_to_path(waypoints, previewed).max() < 1e-3
        path = np.vstack([_tips(ex, arm, prog.q[[int(np.searchsorted(prog.t, prog.reached - 1e-9))]]), waypoints])
        assert distance_to_path(previewed, path).max() < 1e-3
        first = [line for line in text.splitlines() if line.startswith("  movej(")]
        assert len(first) == 1 and "a=2.5000, v=1.0472" in first[0]  # half the UR10's slowest joint's limits


def test_the_iiwa_s_home_lies_inside_its_joint_range():
    """Its right arm's flange solved a whole turn outside (-3.235 rad beyond -3.054): the same pose a turn back."""
    from lfd_pybullet.world import World

    with World(robot="kuka_iiwa") as world:
        for arm in ("left", "right"):
            q = world._home_q[arm]
            assert np.all(q >= world._limits[:, 0]) and np.all(q <= world._limits[:, 1]), (arm, q)
            np.testing.assert_allclose(world.ee_pose(arm)[:3], world.home_pose(arm)[:3], atol=2e-3)


def test_an_obstacle_in_the_way_of_the_approach_is_found_when_the_arm_gets_there(cell):
    from lfd.types import ObjectObservation

    ex, scene, plans, limits, starts, _ = cell
    away = dict(starts, left=starts["left"] + np.array([0.8, -0.3, 0.4, 0.0, 0.0, 0.0]))
    programs = build_program(plans, away, limits)
    left = programs["left"]
    mid = int(np.searchsorted(left.t, left.reached / 2))
    tip = ex.tip_poses("left", left.q[mid])[0]
    post = ObjectObservation("post", np.r_[tip[:3], 0.0, 0.0, 0.0, 1.0], np.array([0.04, 0.04, 0.04]))
    shown = {arm: {"t": p.t, "q": p.q, "turn": p.turn, "reached": p.reached} for arm, p in programs.items()}
    boxes = {arm: plans[arm]["boxes_at_turn"] for arm in plans}
    hits = ex.program_collisions(scene, shown, boxes, obstacles=[post])
    assert hits and hits[0]["arm"] == "left" and hits[0]["with"] == "obstacle post"
    assert 0.1 < hits[0]["t"] < left.t[mid] + 1e-9  # on the way, not at the start
    assert ex.program_collisions(scene, shown, boxes) == []  # without it: clear
