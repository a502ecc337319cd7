"""Corrective demonstrations: the action's window, the cut, the refit, the blend (lfd.learning.correction*)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.learning.correction import cut_part, find_action, window
from lfd.learning.correction_fit import correct_task, crossfade, merge_mixture, progress
from lfd.types import ArmStream, MixtureModel, Recording

SEED = 5


@pytest.fixture(scope="module")
def stages():
    return lfd.create("dtw", "numba"), lfd.create("gmm", "numpy", n_components=6, random_state=0)


def raised(recording: Recording, arm: str = "left", lift_m: float = 0.05) -> Recording:
    """``recording`` with ``arm``'s carry (between its gripper events) raised by a smooth bump of ``lift_m``."""
    stream = recording.arms[arm]
    closed = np.flatnonzero(stream.gripper)
    lo, hi = closed[0], closed[-1]
    pose = stream.pose.copy()
    u = np.linspace(0.0, 1.0, hi - lo + 1)
    pose[lo : hi + 1, 2] += lift_m * np.sin(np.pi * u) ** 2
    arms = {**recording.arms, arm: dataclasses.replace(stream, pose=pose)}
    return dataclasses.replace(recording, arms=arms, name=f"{recording.name}-raised")


def test_the_window_of_a_motion_spans_its_bounding_action_points(assembly):
    carry = window(assembly, "left", "carry")
    grasp, release = (a for a in assembly.actions if a.arm == "left" and a.kind in ("grasp", "release"))
    assert (carry.lo, carry.hi, carry.event) == (grasp.start, release.start, None)
    point = window(assembly, "left", "grasp")
    assert point.lo < grasp.start < point.hi and point.event == grasp.start
    assert window(assembly, "right", 7).action.kind == "carry"  # by index as well as by kind


def test_an_unknown_action_or_arm_is_refused_with_the_list_of_actions(assembly):
    with pytest.raises(DataError, match=r"(?s)no such action.*0: approach left left_pick_1"):
        find_action(assembly, "left", "wave")
    with pytest.raises(DataError, match=r"is the carry of the right arm.*correct.arm=right"):
        find_action(assembly, "left", 7)
    with pytest.raises(DataError, match=r"has actions 0-9"):
        find_action(assembly, "left", 42)
    with pytest.raises(DataError, match=r"(?s)has the arms \['left', 'right'\].*Its actions"):
        find_action(assembly, "middle", "carry")


def test_a_whole_demonstration_is_cut_at_its_gripper_events(assembly, synth):
    stream = synth.recording(seed=SEED).arms["left"]
    closes = np.flatnonzero(~stream.gripper[:-1] & stream.gripper[1:]) + 1
    opens = np.flatnonzero(stream.gripper[:-1] & ~stream.gripper[1:]) + 1
    carry, event = cut_part(stream, assembly, window(assembly, "left", "carry"))
    assert event is None and len(carry.t) == opens[0] - closes[0] + 1
    assert np.array_equal(carry.pose, stream.pose[closes[0] : opens[0] + 1])
    grasp, event = cut_part(stream, assembly, window(assembly, "left", "grasp"))
    assert grasp.gripper[event] and not grasp.gripper[event - 1]  # the close lies inside, at ``event``


def test_a_grasp_correction_without_its_gripper_event_is_refused(assembly, synth):
    stream = synth.recording(seed=SEED).arms["left"]
    closed = np.flatnonzero(stream.gripper)
    part = ArmStream(t=stream.t[closed] - stream.t[closed[0]], pose=stream.pose[closed], gripper=stream.gripper[closed])
    with pytest.raises(DataError, match=r"holds no gripper event.*always closed.*correct.action=approach"):
        cut_part(part, assembly, window(assembly, "left", "grasp"), "'carry-only'")


def test_the_correction_changes_only_its_window_and_keeps_it_smooth(assembly, synth, stages):
    correction = raised(synth.recording(seed=SEED))
    new, record = correct_task(assembly, "left", "carry", correction, *stages)
    part = window(assembly, "left", "carry")
    old, fixed = assembly.arms["left"].trajectory, new.arms["left"].trajectory
    # bit for bit outside the window, in the other arm, and in everything but the corrected arm
    assert np.array_equal(fixed.pose[: part.lo + 1], old.pose[: part.lo + 1])
    assert np.array_equal(fixed.pose[part.hi :], old.pose[part.hi :])
    assert np.array_equal(fixed.covariance[part.hi :], old.covariance[part.hi :])
    assert new.arms["right"] is assembly.arms["right"]
    assert new.actions == assembly.actions and new.objects == assembly.objects and new.labels == assembly.labels
    assert new.action_points == assembly.action_points
    # the carry is higher now, by about the correction's lift
    mid = (part.lo + part.hi) // 2
    assert 0.03 < fixed.pose[mid, 2] - old.pose[mid, 2] < 0.07
    # continuity: the step across each end of the window is the old trajectory's, to within a millimetre;
    # a jump in position or velocity would show the correction's full change there (centimetres)
    change = np.abs(fixed.pose[:, 2] - old.pose[:, 2]).max()
    assert change > 0.03
    for k in (part.lo, part.hi - 1):
        np.testing.assert_allclose(fixed.pose[k + 1] - fixed.pose[k], old.pose[k + 1] - old.pose[k], atol=1e-3)
    assert np.allclose(np.linalg.norm(fixed.pose[:, 3:], axis=1), 1.0)
    assert record["action"] == {"index": 2, "kind": "carry", "object": "left_place_1"}
    assert new.provenance["correction"] == record and new.provenance["corrections"] == [record]
    assert new.version == 0 and record["of_version"] == assembly.version


def test_a_correction_of_an_arm_the_recording_lacks_is_refused(assembly, synth, stages):
    rec = synth.recording(seed=SEED)
    one_arm = dataclasses.replace(rec, arms={"right": rec.arms["right"]})
    with pytest.raises(DataError, match=r"holds no stream for the left arm.*\['right'\]"):
        correct_task(assembly, "left", "carry", one_arm, *stages)


def test_a_grasp_correction_moves_the_grasp_offset_to_the_demonstrated_one(assembly, synth, stages):
    rec = synth.recording(seed=SEED)
    new, record = correct_task(assembly, "left", "grasp", rec, *stages)
    assert record["updated_offsets"] == ["grasp_offset"]
    before, after = assembly.action_points["left"][0], new.action_points["left"][0]
    assert after.grasp == before.grasp and not np.array_equal(after.grasp_offset, before.grasp_offset)
    np.testing.assert_array_equal(after.release_offset, before.release_offset)


def test_progress_runs_from_zero_to_one_and_waits_where_the_pose_does():
    pose = np.zeros((5, 7))
    pose[:, 6] = 1.0
    pose[:, 0] = [0.0, 0.0, 0.1, 0.3, 0.3]
    np.testing.assert_allclose(progress(pose), [0.0, 0.0, 1 / 3, 1.0, 1.0])
    np.testing.assert_allclose(progress(np.tile(pose[0], (3, 1))), [0.0, 0.5, 1.0])


def test_the_crossfade_starts_and_ends_on_the_old_poses():
    rng = np.random.default_rng(0)
    old, new = np.tile([0, 0, 0, 0, 0, 0, 1.0], (30, 1)), np.tile([0, 0, 0.1, 0, 0, 0, 1.0], (30, 1))
    old[:, 0] = rng.normal(size=30)
    out, w = crossfade(old, new, 6)
    assert w[0] == w[-1] == 0.0 and np.all(w[6:-6] == 1.0)
    np.testing.assert_array_equal(out[[0, -1]], old[[0, -1]])
    np.testing.assert_allclose(out[10:20, 2], 0.1)


def test_merging_keeps_the_outside_components_bit_for_bit():
    def mixture(times):
        k = len(times)
        means = np.column_stack([times, np.zeros((k, 7))])
        return MixtureModel(np.full(k, 1.0 / k), means, np.tile(np.eye(8), (k, 1, 1)))

    old, segment = mixture([1.0, 3.0, 5.0, 7.0]), mixture([2.5, 3.5, 4.5])
    merged = merge_mixture(old, segment, 2.0, 6.0)
    assert merged.means[:, 0].tolist() == [1.0, 2.5, 3.5, 4.5, 7.0]
    assert merged.priors[[0, -1]].tolist() == [0.25, 0.25] and np.isclose(merged.priors.sum(), 1.0)
