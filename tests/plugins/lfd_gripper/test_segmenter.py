"""Segmenter ``gripper`` on synthetic recordings with gripper events and objects."""

from __future__ import annotations

import dataclasses
from itertools import pairwise

import numpy as np
import pytest

import lfd
from lfd.errors import DataError, ParameterError
from lfd.types import ArmStream


def _segment(synth, recs, selected=(0, 1), **params):
    arms = synth.arm_results(recs, selected)
    return lfd.create("segmenter", "gripper", **params).segment(recs, arms), arms


def test_labels_follow_the_paper(synth):
    recs = [synth.recording(i) for i in range(3)]
    seg, _ = _segment(synth, recs)
    assert seg.labels == {"left_pick_1": "A", "left_place_1": "C", "right_pick_1": "B", "right_place_1": "C"}
    # Object poses and sizes are the reference recording's (recording 0) perceptions.
    seen = {o.name: o for o in recs[0].objects}
    for obj in seg.objects:
        np.testing.assert_array_equal(obj.pose, seen[seg.labels[obj.name]].pose)
        np.testing.assert_array_equal(obj.size, seen[seg.labels[obj.name]].size)


def test_actions_cover_each_trajectory_in_order(synth):
    recs = [synth.recording(i) for i in range(3)]
    seg, arms = _segment(synth, recs)
    assert seg.arm_order == ("left", "right")
    for arm in ("left", "right"):
        acts = [a for a in seg.actions if a.arm == arm]
        assert [a.kind for a in acts] == ["approach", "grasp", "carry", "release", "retreat"]
        assert acts[0].start == 0 and acts[-1].stop == len(arms[arm].trajectory.t)
        assert all(a.stop == b.start for a, b in pairwise(acts))
        assert acts[1].object_id == f"{arm}_pick_1" and acts[3].object_id == f"{arm}_place_1"


def test_action_points_are_the_closest_trajectory_points(synth):
    recs = [synth.recording(i) for i in range(3)]
    seg, arms = _segment(synth, recs)
    for arm in ("left", "right"):
        traj = arms[arm].trajectory.pose
        point = seg.action_points[arm][0]
        for kind, edge in (("grasp", 1), ("release", -1)):
            index = next(a.start for a in seg.actions if a.arm == arm and a.kind == kind)
            per_rec = getattr(point, f"{kind}_per_recording")
            assert index == getattr(point, kind) == int(round(np.mean(per_rec)))
            for sel, found in zip((0, 1), per_rec):
                stream = recs[sel].arms[arm]
                sample = int(np.flatnonzero(np.diff(stream.gripper.astype(int)) == edge)[0]) + 1
                dist = np.linalg.norm(traj[:, :3] - stream.pose[sample, :3], axis=1)  # orientation is constant
                assert found == int(np.argmin(dist))
                assert dist[index] < 0.02


def test_arm_order_follows_the_first_grasp(synth):
    recs = [synth.recording(i, order=("right", "left")) for i in range(2)]
    seg, _ = _segment(synth, recs)
    assert seg.arm_order == ("right", "left")
    assert seg.actions[0].arm == "right" and seg.actions[-1].arm == "left"
    assert seg.first_grasp_s["right"] < seg.first_grasp_s["left"]


def test_two_grasps_per_arm_are_counted_per_arm(synth):
    plan = {"left": (("A", "on"), ("B", "front"))}
    recs = [synth.recording(i, plan=plan) for i in range(2)]
    seg, _ = _segment(synth, recs)
    labels = seg.labels
    assert labels["left_pick_2"] == "B" and labels["left_place_2"] == "C"
    kinds = [a.kind for a in seg.actions if a.arm == "left"]
    assert kinds == ["approach", "grasp", "carry", "release"] * 2 + ["retreat"]


def test_a_regrasped_box_is_one_grasp(synth):
    rec = synth.recording(0)
    left = rec.arms["left"]
    on = int(np.flatnonzero(np.diff(left.gripper.astype(int)) == 1)[0]) + 1
    grip = left.gripper.copy()
    grip[on + 1 : on + 3] = False  # the box slips right after the grasp and is grasped again
    broken = dataclasses.replace(rec, arms={**rec.arms, "left": ArmStream(left.t, left.pose, grip)})
    seg, _ = _segment(synth, [broken, synth.recording(1)])
    assert [a.kind for a in seg.actions if a.arm == "left"].count("grasp") == 1


def test_no_gripper_event(synth):
    recs = [synth.recording(0, skip_grasp="left"), synth.recording(1)]
    with pytest.raises(DataError, match=r"'synthetic-0', arm 'left', has no gripper event: .*stays open"):
        _segment(synth, recs)


def test_unpaired_gripper_events(synth):
    rec = synth.recording(0)
    left = rec.arms["left"]
    grip = left.gripper.copy()
    grip[-5:] = True
    broken = dataclasses.replace(rec, arms={**rec.arms, "left": ArmStream(left.t, left.pose, grip)})
    with pytest.raises(DataError, match=r"unpaired gripper events: .*closed at the end"):
        _segment(synth, [broken, synth.recording(1)])


def test_disagreeing_number_of_grasps_names_the_recordings(synth):
    recs = [synth.recording(0, plan={"left": (("A", "on"), ("B", "front"))}), synth.recording(1)]
    with pytest.raises(DataError, match=r"disagree on the number of grasps: .*'synthetic-0': 2, 'synthetic-1': 1"):
        _segment(synth, recs)


def test_no_objects_perceived(synth):
    recs = [dataclasses.replace(synth.recording(0), objects=()), synth.recording(1)]
    with pytest.raises(DataError, match=r"has no perceived objects: expected the objects on the table"):
        _segment(synth, recs)


def test_grasp_without_an_object_nearby(synth):
    rec = synth.recording(0)
    far = tuple(synth.box(o.name, o.pose[:2] + [0.0, 0.5] if o.name == "A" else o.pose[:2]) for o in rec.objects)
    recs = [dataclasses.replace(rec, objects=far), synth.recording(1)]
    with pytest.raises(
        DataError,
        match=r"grasp at sample \d+ has no object within grasp_tolerance_m=0.05 m: "
        r".*the nearest, 'C', 0\.\d+ m away from the gripper",
    ):
        _segment(synth, recs)


def test_release_without_an_object_nearby(synth):
    recs = [synth.recording(i) for i in range(2)]
    with pytest.raises(DataError, match=r"release at sample \d+ has no object within place_tolerance_m=0.01 m"):
        _segment(synth, recs, place_tolerance_m=0.01)


def test_selected_recordings_showing_different_tasks(synth):
    rec = synth.recording(1)
    swapped = tuple(dataclasses.replace(o, name={"A": "B", "B": "A"}.get(o.name, o.name)) for o in rec.objects)
    recs = [synth.recording(0), dataclasses.replace(rec, objects=swapped)]
    with pytest.raises(
        DataError,
        match=r"Grasp 1 of arm 'left' moves 'B' to 'C' in recording 'synthetic-1': "
        r"expected 'A' to 'C'",
    ):
        _segment(synth, recs)


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match=r"'grasp_tolerance_m' parameter of GripperSegmenter must be a float"):
        lfd.create("segmenter", "gripper", grasp_tolerance_m=-1.0)


def test_release_with_no_other_object(synth):
    rec = synth.recording(0)
    only_a = tuple(o for o in rec.objects if o.name == "A")
    recs = [dataclasses.replace(rec, objects=only_a), synth.recording(1)]
    with pytest.raises(
        DataError,
        match=r"release at sample \d+: expected another object besides 'A' to place it "
        r"with, received only \['A'\]",
    ):
        _segment(synth, recs)


def test_gripper_offsets_and_relations_are_recorded(synth):
    recs = [synth.recording(i) for i in range(3)]
    seg, _ = _segment(synth, recs)
    left, right = seg.action_points["left"][0], seg.action_points["right"][0]
    assert (left.relation, right.relation) == ("on", "next_to")
    # The tool tip touches the top face's centre (teacher noise of a few millimetres).
    np.testing.assert_allclose(left.grasp_offset[:3], [0.0, 0.0, 0.03], atol=0.008)
    np.testing.assert_allclose(left.placed_offset[:3], [0.0, 0.0, 0.06], atol=0.01)  # A on top of C
    assert abs(right.placed_offset[1] + 0.12) < 0.01  # B beside C, 2 cm gap


def test_a_box_dropped_from_high_above_its_place_and_regrasped_is_one_grasp(synth):
    rec = synth.recording(0)
    left = rec.arms["left"]
    grip = left.gripper.copy()
    on = int(np.flatnonzero(np.diff(grip.astype(int)) == 1)[0]) + 1
    pose = left.pose.copy()
    pose[on + 1 : on + 4, 2] += 0.10  # lifted 10 cm, the box drops, the teacher goes back down for it
    grip[on + 2 : on + 4] = False
    broken = dataclasses.replace(rec, arms={**rec.arms, "left": ArmStream(left.t, pose, grip)})
    seg, _ = _segment(synth, [broken, synth.recording(1)])
    assert [a.kind for a in seg.actions if a.arm == "left"].count("grasp") == 1
