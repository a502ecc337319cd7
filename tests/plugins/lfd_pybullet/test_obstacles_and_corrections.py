"""The simulated cell with obstacles the demonstrations never saw, and a stored task repaired by one correction."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.learning.correction_fit import correct_task
from lfd.online.obstacles import parse_obstacles
from lfd_pybullet.faults import low_carry, obstacle_on_path

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def scene(synth):
    return synth.scene(seed=3)


@pytest.fixture(scope="module")
def executors():
    made = {avoid: lfd.create("executor", "pybullet", render=False, avoid=avoid) for avoid in (False, True)}
    yield made
    for ex in made.values():
        ex.close()


def test_an_obstacle_on_the_carry_is_hit_as_learned_and_cleared_when_avoided(assembly, scene, executors):
    post = obstacle_on_path(assembly, scene, "left")
    hit = executors[False].preview(assembly, scene, obstacles=[post])
    assert hit.checks["no_collision"] is False and hit.details["collisions"]["left"][0]["obstacle"] == "post"
    assert hit.details["obstacle_clearance_m"]["left"] < 0.0
    clear = executors[True].preview(assembly, scene, obstacles=[post])
    assert clear.success, (clear.failed, clear.details.get("avoidance"))
    assert clear.details["obstacle_clearance_m"]["left"] > 0.04  # measured by pybullet, links and held box
    left = clear.details["avoidance"]["left"]
    assert left["feasible"] and 0.02 < left["max_deviation_m"] < 0.3
    assert clear.details["avoidance"]["right"]["max_deviation_m"] == 0.0  # the other arm plays as learned


def test_a_contact_names_the_arms_link_or_held_box_and_when(assembly, scene, executors):
    low = executors[False].preview(assembly, scene, obstacles=[obstacle_on_path(assembly, scene, "left")])
    tall = executors[False].preview(
        assembly, scene, obstacles=[obstacle_on_path(assembly, scene, "left", overlap_m=0.3)]
    )
    assert {c["with"] for c in low.details["collisions"]["left"]} == {"A"}  # the carried box hits a low post
    first = tall.details["collisions"]["left"][0]
    assert (first["with"], first["link_name"]) == ("arm", "wrist_2_link")  # the wrist hits a tall one
    for report in (low, tall):
        for contact in report.details["collisions"]["left"]:
            touched = f"left_{contact['link_name']}" if contact["with"] == "arm" else contact["with"]
            assert touched in {*report.link_tracks, *report.object_tracks}, contact
            assert report.frame_times[0] <= contact["t"] <= report.frame_times[-1]


def test_no_way_around_is_said_before_anything_moves(assembly, scene):
    # a post right beside the grasp point: the arm's wrist cannot keep 5 cm from it at the grasp
    # (planner=band: the elastic band's own words; auto's are in test_planner.py)
    a = {o.name: o for o in scene}["A"]
    post = parse_obstacles(
        [{"name": "post", "position": [a.pose[0] - 0.075, a.pose[1], 0.85], "size": [0.04, 0.04, 0.2]}]
    )[0]
    band = lfd.create("executor", "pybullet", render=False, planner="band")
    try:
        report = band.preview(assembly, scene, obstacles=[post])
    finally:
        band.close()
    assert not report.success and report.checks == {"no_collision": False}
    assert "left arm: the path stays" in report.details["infeasible"]
    assert "sim_time_s" not in report.details  # nothing was simulated


def test_an_obstacle_on_a_box_to_pick_is_refused(assembly, scene, executors):
    a = {o.name: o for o in scene}["A"]
    post = parse_obstacles([{"name": "post", "position": a.pose[:3].tolist(), "size": [0.03, 0.03, 0.3]}])[0]
    with pytest.raises(DataError, match=r"Obstacle 'post'.*overlaps the task's object\(s\) \['A'\]"):
        executors[True].preview(assembly, scene, obstacles=[post])


def test_a_corrective_demonstration_repairs_a_too_low_carry(assembly, scene, executors):
    faulty = low_carry(assembly, "left", depth_m=0.2)
    before = executors[False].preview(faulty, scene)
    assert not before.success and not before.checks["C_in_place"]  # the carried box pushed C away
    teacher = lfd.create("source", "sim", n_teachers=1, mistake_probability=0.0)
    correction = teacher.load(seed=0, start=7)[0]  # a whole demonstration: its carry is cut out
    fixed, record = correct_task(
        faulty, "left", "carry", correction, lfd.create("dtw", "numba"), lfd.create("gmm", "numpy")
    )
    after = executors[False].preview(fixed, scene)
    assert after.success, after.failed
    assert record["recording"] == "sim-teacher-7" and record["max_change_m"] > 0.1
    # the right arm and the left arm outside the carry are the faulty task's, bit for bit
    assert fixed.arms["right"] is faulty.arms["right"]
    hi = record["window"][1]
    assert np.array_equal(fixed.arms["left"].trajectory.pose[hi:], faulty.arms["left"].trajectory.pose[hi:])
