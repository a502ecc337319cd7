"""Executor ``dryrun``: kinematic prediction of the (adapted) reproduction."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import NoMatchError


def test_adapted_reproduction_succeeds_on_moved_and_turned_objects(synth, assembly):
    report = lfd.create("executor", "dryrun").execute(assembly, synth.scene(0.05, 20.0, seed=1))
    assert report.success, report.failed
    assert {"left_grasps_A", "A_on_C", "right_grasps_B", "B_next_to_C", "left_retreated", "right_retreated"} <= set(
        report.checks
    )


def test_plain_replay_fails_on_moved_objects_and_names_the_checks(synth, assembly):
    report = lfd.create("executor", "dryrun", adapt=False).execute(assembly, synth.scene(0.05, seed=1))
    assert not report.success
    assert {"left_grasps_A", "A_on_C"} <= set(report.failed)
    assert report.details["left_grasp_gap_m"] > 0.01


def test_plain_replay_succeeds_where_the_objects_were_demonstrated(synth, assembly):
    report = lfd.create("executor", "dryrun", adapt=False).preview(assembly, synth.scene(0.0))
    assert report.success, report.failed


def test_tracks_for_the_run_log(synth, assembly):
    report = lfd.create("executor", "dryrun", fps=5.0).preview(assembly, synth.scene(0.03, seed=2))
    n = len(report.frame_times)
    # The arms act one after the other; each plays its trajectory without the waiting at home.
    duration = sum(float(assembly.arms[a].trajectory.t[-1] - assembly.arms[a].trajectory.t[0]) for a in assembly.arms)
    assert duration / 5 < report.frame_times[-1] < duration * 0.75 and report.frames is None
    assert set(report.arm_tracks) == {"left", "right"} and set(report.object_tracks) == {"A", "B", "C"}
    assert all(v.shape == (n, 7) for v in [*report.arm_tracks.values(), *report.object_tracks.values()])
    a = report.object_tracks["A"]
    assert np.linalg.norm(a[-1, :3] - a[0, :3]) > 0.2  # A travelled onto C
    assert np.allclose(report.object_tracks["C"], report.object_tracks["C"][0])


def test_a_scene_without_a_task_object(synth, assembly):
    scene = [o for o in synth.scene(0.0) if o.name != "B"]
    with pytest.raises(NoMatchError, match=r"right_pick_1 \(B, .*\) is missing from the scene"):
        lfd.create("executor", "dryrun").execute(assembly, scene)


def test_a_post_on_the_carry_is_a_contact_of_the_held_box_at_its_time(synth, assembly):
    from lfd_pybullet.faults import obstacle_on_path  # numpy only: a post where the left arm carries A

    scene = synth.scene(seed=3)
    post = obstacle_on_path(assembly, scene, "left")
    report = lfd.create("executor", "dryrun", avoid=False).preview(assembly, scene, obstacles=[post])
    assert report.checks["no_collision"] is False
    (contact,) = report.details["collisions"]["left"]
    assert (contact["obstacle"], contact["with"]) == ("post", "A") and "right" not in report.details["collisions"]
    frame = int(np.searchsorted(report.frame_times, contact["t"]))  # on the tracks' timeline: A is at the post then
    a_size = {o.name: o for o in scene}["A"].size
    gap = np.abs(report.object_tracks["A"][frame, :2] - post.pose[:2]) - (a_size[:2] + post.size[:2]) / 2
    assert gap.max() < 0.02, gap
    clear = lfd.create("executor", "dryrun").preview(assembly, scene, obstacles=[post])  # bent around it
    assert clear.checks["no_collision"] and clear.details["collisions"] == {}
