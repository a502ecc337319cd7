"""Reproduction that follows the perceived objects (lfd/adapt.py)."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import adapt as ad
from lfd import quaternion as quat
from lfd.matching import assign


def test_plain_replay_is_the_learned_trajectory(assembly):
    for arm in assembly.arms:
        np.testing.assert_allclose(ad.adapt_trajectory(assembly, arm, None), assembly.arms[arm].trajectory.pose,
                                   atol=1e-12)


def test_unmoved_objects_leave_the_trajectory_alone_unless_pinned(assembly):
    scene = {o.name: o for o in assembly.objects}  # the demonstrated objects themselves
    for arm in assembly.arms:
        learned = assembly.arms[arm].trajectory.pose
        np.testing.assert_allclose(ad.adapt_trajectory(assembly, arm, scene, pin=False), learned, atol=1e-12)
        pinned = ad.adapt_trajectory(assembly, arm, scene)
        # Pinning only corrects the neighbourhood of the action points, by the learned trajectory's error there.
        assert 0.0 < np.abs(pinned - learned).max() < 0.02
        np.testing.assert_allclose(pinned[[0, -1]], learned[[0, -1]], atol=1e-12)


@pytest.mark.parametrize("shift, turn", [(0.05, 0.0), (0.08, 20.0), (0.0, 30.0)])
@pytest.mark.parametrize("pin", [False, True])
def test_action_points_keep_their_pose_relative_to_the_moved_objects(synth, assembly, shift, turn, pin):
    assignment = assign(assembly, synth.scene(shift, turn, seed=4))
    demo = {o.name: o for o in assembly.objects}
    for arm in assembly.arms:
        learned = assembly.arms[arm].trajectory.pose
        out = ad.adapt_trajectory(assembly, arm, assignment, pin=pin)
        points = assembly.provenance["action_points"][arm][0]
        for a in assembly.actions:
            if a.arm != arm or a.kind not in ("grasp", "release"):
                continue
            seen = assignment[a.object_id]
            if pin:  # exactly the demonstrated gripper offset from the perceived object
                want = ad.pinned_pose(demo[a.object_id], seen, points[f"{a.kind}_offset"])
                np.testing.assert_allclose(out[a.start, :3], want[:3], atol=1e-9)
                assert quat.angle_deg(out[a.start, 3:], want[3:]) < 1e-6
                continue
            want = ad.relative(demo[a.object_id].pose, learned[a.start])
            got = ad.relative(seen.pose, out[a.start])
            np.testing.assert_allclose(got[:3], want[:3], atol=1e-9)
            assert quat.angle_deg(got[3:], want[3:]) < 1e-6
        # The arm starts and ends where it was taught (home), and moves smoothly in between.
        np.testing.assert_allclose(out[[0, -1]], learned[[0, -1]], atol=1e-12)
        step = np.linalg.norm(np.diff(out[:, :3], axis=0), axis=1).max()
        assert step < np.linalg.norm(np.diff(learned[:, :3], axis=0), axis=1).max() + 0.01


def test_rotation_only_turns_the_trajectory_near_the_object(synth, assembly):
    assignment = assign(assembly, synth.scene(0.0, 30.0, seed=5))
    out = ad.adapt_trajectory(assembly, "left", assignment)
    learned = assembly.arms["left"].trajectory.pose
    far = np.linalg.norm(learned[:, :3] - assembly.objects[0].pose[:3], axis=1) > 2 * ad.ROTATION_RADIUS_M
    far &= np.linalg.norm(learned[:, :3] - assembly.objects[1].pose[:3], axis=1) > 2 * ad.ROTATION_RADIUS_M
    assert far.any()
    np.testing.assert_allclose(out[far, :3], learned[far, :3], atol=0.015)  # only the perception noise moves it


def test_gripper_command_closes_between_grasp_and_release(assembly):
    closed = ad.gripper_command(assembly, "left")
    grasp = next(a.start for a in assembly.actions if a.arm == "left" and a.kind == "grasp")
    release = next(a.start for a in assembly.actions if a.arm == "left" and a.kind == "release")
    assert closed[grasp:release].all() and not closed[:grasp].any() and not closed[release:].any()


def test_box_symmetry_picks_the_smallest_turn(synth):
    demo = synth.box("B")
    for deg, want in ((170.0, -10.0), (80.0, -10.0), (30.0, 30.0)):
        assert np.degrees(ad.box_yaw_delta(demo, synth.box("B", yaw_rad=np.radians(deg)))) == pytest.approx(want)
    long_box = synth.box("B").__class__("L", synth.box("B").pose, [0.1, 0.05, 0.05])
    turned = long_box.__class__("L", synth.box("B", yaw_rad=np.radians(100.0)).pose, long_box.size)
    assert np.degrees(ad.box_yaw_delta(long_box, turned)) == pytest.approx(-80.0)


def test_relation_and_distance(synth):
    c = synth.box("C")
    top = c.pose[2] + c.size[2] / 2
    on = synth.box("A", c.pose[:2])
    on = on.__class__("A", np.r_[on.pose[:2], top + 0.03, on.pose[3:]], on.size)
    beside = synth.box("B", (c.pose[0], c.pose[1] - 0.12))
    far = synth.box("B", (c.pose[0], c.pose[1] - 0.4))
    assert [ad.relation(o, c) for o in (on, beside, far)] == ["on", "next_to", "apart"]
    assert ad.footprint_gap(beside, c) == pytest.approx(0.02)
    assert ad.point_box_distance(c.pose[:3], c) == 0.0
    assert ad.point_box_distance(c.pose[:3] + [0, 0, 0.1], c) == pytest.approx(0.07)


def test_placements_describe_the_demonstration(assembly):
    got = [(p.arm, p.pick, p.place, p.relation) for p in ad.placements(assembly)]
    assert got == [("left", "left_pick_1", "left_place_1", "on"), ("right", "right_pick_1", "right_place_1", "next_to")]


def test_pinned_heights_follow_the_perceived_top_faces(assembly):
    """A box seen shorter is gripped lower; a taller carried box is released higher, by the same amount."""
    import dataclasses

    demo = {o.name: o for o in assembly.objects}
    # perceived height minus demonstrated height, per labelled object (left_pick_1, left_place_1, ...)
    taller = {name: {"pick": 0.004, "place": -0.003}[name.split("_")[1]] * (1 if "left" in name else -1.5)
              for name in demo}
    scene = {name: dataclasses.replace(o, size=o.size + [0.0, 0.0, taller[name]]) for name, o in demo.items()}
    for arm in assembly.arms:
        same = ad.adapt_trajectory(assembly, arm, demo)
        seen = ad.adapt_trajectory(assembly, arm, scene)
        held = None
        for a in sorted((a for a in assembly.actions if a.arm == arm and a.kind in ("grasp", "release")),
                        key=lambda a: a.start):
            want = taller[a.object_id] / 2 if a.kind == "grasp" else taller[a.object_id] / 2 + taller[held]
            assert seen[a.start, 2] - same[a.start, 2] == pytest.approx(want, abs=1e-9), (arm, a.kind)
            held = a.object_id if a.kind == "grasp" else None
