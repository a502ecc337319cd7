"""Reproduction that follows the perceived objects (lfd/online/reproduction.py)."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import geometry
from lfd import quaternion as quat
from lfd.online import reproduction as rep
from lfd.online.matching import assign


def test_plain_replay_is_the_learned_trajectory(assembly):
    for arm in assembly.arms:
        np.testing.assert_allclose(
            rep.adapt_trajectory(assembly, arm, None), assembly.arms[arm].trajectory.pose, atol=1e-12
        )


def test_unmoved_objects_leave_the_trajectory_alone_unless_pinned(assembly):
    scene = {o.name: o for o in assembly.objects}  # the demonstrated objects themselves
    for arm in assembly.arms:
        learned = assembly.arms[arm].trajectory.pose
        np.testing.assert_allclose(rep.adapt_trajectory(assembly, arm, scene, pin=False), learned, atol=1e-12)
        pinned = rep.adapt_trajectory(assembly, arm, scene)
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
        out = rep.adapt_trajectory(assembly, arm, assignment, pin=pin)
        points = assembly.action_points[arm][0]
        for a in assembly.actions:
            if a.arm != arm or a.kind not in ("grasp", "release"):
                continue
            seen = assignment[a.object_id]
            if pin:  # exactly the demonstrated gripper offset from the perceived object
                want = rep.pinned_pose(demo[a.object_id], seen, getattr(points, f"{a.kind}_offset"))
                np.testing.assert_allclose(out[a.start, :3], want[:3], atol=1e-9)
                assert quat.angle_deg(out[a.start, 3:], want[3:]) < 1e-6
                continue
            want = geometry.relative(demo[a.object_id].pose, learned[a.start])
            got = geometry.relative(seen.pose, out[a.start])
            np.testing.assert_allclose(got[:3], want[:3], atol=1e-9)
            assert quat.angle_deg(got[3:], want[3:]) < 1e-6
        # The arm starts and ends where it was taught (home), and moves smoothly in between.
        np.testing.assert_allclose(out[[0, -1]], learned[[0, -1]], atol=1e-12)
        step = np.linalg.norm(np.diff(out[:, :3], axis=0), axis=1).max()
        assert step < np.linalg.norm(np.diff(learned[:, :3], axis=0), axis=1).max() + 0.01


def test_rotation_only_turns_the_trajectory_near_the_object(synth, assembly):
    assignment = assign(assembly, synth.scene(0.0, 30.0, seed=5))
    out = rep.adapt_trajectory(assembly, "left", assignment)
    learned = assembly.arms["left"].trajectory.pose
    far = np.linalg.norm(learned[:, :3] - assembly.objects[0].pose[:3], axis=1) > 2 * rep.ROTATION_RADIUS_M
    far &= np.linalg.norm(learned[:, :3] - assembly.objects[1].pose[:3], axis=1) > 2 * rep.ROTATION_RADIUS_M
    assert far.any()
    np.testing.assert_allclose(out[far, :3], learned[far, :3], atol=0.015)  # only the perception noise moves it


def test_gripper_command_closes_between_grasp_and_release(assembly):
    closed = rep.gripper_command(assembly, "left")
    grasp = next(a.start for a in assembly.actions if a.arm == "left" and a.kind == "grasp")
    release = next(a.start for a in assembly.actions if a.arm == "left" and a.kind == "release")
    assert closed[grasp:release].all() and not closed[:grasp].any() and not closed[release:].any()


def test_pinned_heights_follow_the_perceived_top_faces(assembly):
    """A box seen shorter is gripped lower; a taller carried box is released higher, by the same amount."""
    import dataclasses

    demo = {o.name: o for o in assembly.objects}
    # perceived height minus demonstrated height, per labelled object (left_pick_1, left_place_1, ...)
    taller = {
        name: {"pick": 0.004, "place": -0.003}[name.split("_")[1]] * (1 if "left" in name else -1.5) for name in demo
    }
    scene = {name: dataclasses.replace(o, size=o.size + [0.0, 0.0, taller[name]]) for name, o in demo.items()}
    for arm in assembly.arms:
        same = rep.adapt_trajectory(assembly, arm, demo)
        seen = rep.adapt_trajectory(assembly, arm, scene)
        held = None
        for a in sorted(
            (a for a in assembly.actions if a.arm == arm and a.kind in ("grasp", "release")), key=lambda a: a.start
        ):
            want = taller[a.object_id] / 2 if a.kind == "grasp" else taller[a.object_id] / 2 + taller[held]
            assert seen[a.start, 2] - same[a.start, 2] == pytest.approx(want, abs=1e-9), (arm, a.kind)
            held = a.object_id if a.kind == "grasp" else None
