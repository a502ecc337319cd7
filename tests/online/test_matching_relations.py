"""Matching by sizes and relations (issue 25): wherever the boxes are, refused beyond the task's reach."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lfd import quaternion as quat
from lfd.errors import NoMatchError
from lfd.geometry import distinct_objects
from lfd.online.matching import best_match
from lfd.online.relations import relations, rigid_fit
from lfd.types import Candidate, ObjectObservation

#: the simulated cell's arms (plugins/lfd_pybullet/layout.py) with a UR10's reach
UR10 = {
    arm: {"base": [0.0, y, 0.95], "reach_m": 1.30, "tool_m": 0.10, "robot": "UR10"}
    for arm, y in (("left", 0.30), ("right", -0.30))
}


def _candidates(task):
    return [Candidate(task.name, 1, distinct_objects(task.objects, task.labels))]


def _moved(scene, shift, turn_deg, about=(0.75, 0.0)):
    """``scene`` turned by ``turn_deg`` about ``about`` and shifted by ``shift`` (a rigid move on the table)."""
    turn = np.radians(turn_deg)
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    q = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), turn)
    out = []
    for o in scene:
        pose = o.pose.copy()
        pose[:2] = rot @ (o.pose[:2] - about) + about + shift
        pose[3:] = quat.multiply(q, o.pose[3:])
        out.append(dataclasses.replace(o, pose=pose))
    return out


def test_a_moved_and_turned_scene_matches_and_says_what_was_compared(synth, assembly):
    scene = _moved(synth.scene(0.0), shift=np.array([0.10, -0.05]), turn_deg=45.0)
    result = best_match(_candidates(assembly), scene, workspace=UR10)
    assert result.task == "assembly" and result.assignment["left_pick_1"] == "A"
    assert 0.0 < result.score < best_match(_candidates(assembly), synth.scene(0.0)).score
    assert "turned 45 deg" in result.why and "every box apart from the others: as demonstrated" in result.why
    assert "within the UR10's reach" in result.why


def test_a_scene_with_a_different_relation_does_not_match(synth, assembly):
    c = synth.box("C")
    on_c = dataclasses.replace(synth.box("A"), pose=np.r_[c.pose[:2], c.pose[2] + 0.06, 0.0, 0.0, 0.0, 1.0])
    with pytest.raises(
        NoMatchError,
        match=r"standing on or beside each other as in the demonstrations, .* Nearest candidates: 'assembly' v1: "
        r"in the "
        r"demonstrations left_pick_1 \(A, .*\) stands apart from left_place_1/right_place_1 \(C, .*\), in the "
        r"scene 'A' stands on 'C'",
    ) as caught:
        best_match(_candidates(assembly), [on_c, synth.box("B"), c])
    assert caught.value.why.startswith("no match: compared the objects' sizes (size_tolerance_m=0.01) and their rel")


def test_boxes_beside_each_other_differ_from_boxes_apart(synth, assembly):
    c = synth.box("C")
    beside = synth.box("B", (0.75, c.pose[1] - 0.06 - 0.04 - 0.005))  # 5 mm from C's -y face
    with pytest.raises(
        NoMatchError, match=r"stands apart from .*, in the scene '(B' stands beside 'C|C' stands beside 'B)'"
    ):
        best_match(_candidates(assembly), [synth.box("A"), beside, c])
    # Perception noise at a threshold does not flip a relation: 2 cm + 5 mm apart is still apart.
    near = synth.box("B", (0.75, c.pose[1] - 0.06 - 0.04 - 0.025))
    assert best_match(_candidates(assembly), [synth.box("A"), near, c]).task == "assembly"


def test_a_box_outside_the_workspace_is_refused_with_its_reason(synth, assembly):
    scene = [synth.box("A"), synth.box("B", (1.30, -0.60)), synth.box("C")]
    # Within the demonstrations' margin it matches, but the right arm cannot reach B there.
    with pytest.raises(
        NoMatchError,
        match=r"refused: .*'assembly' v1: outside the robot's workspace: right_pick_1 \('B'\) at "
        r"\[1\.30, -0\.60, 0\.78\] puts the right arm's flange 1\.33 m from its base at \[0\.00, -0\.30, 0\.95\], "
        r"and the UR10 reaches 1\.30 m",
    ) as caught:
        best_match(_candidates(assembly), scene, workspace=UR10, margin_m=1.0)
    assert caught.value.why.startswith("refused: ")
    # An executor that declares no workspace checks none.
    assert best_match(_candidates(assembly), scene, margin_m=1.0).task == "assembly"


def test_a_box_beyond_the_demonstrations_spread_is_refused(synth, assembly):
    scene = [synth.box("A", (0.65, -0.15)), synth.box("B", (0.40, -0.60)), synth.box("C")]  # A 45 cm off
    with pytest.raises(
        NoMatchError,
        match=r"beyond the demonstrations' spread: left_pick_1 \('A'\) stands 0\.45 m from where the "
        r"demonstrations had it \(\[0\.65, 0\.30\]\), more than the margin of 0\.40 m",
    ):
        best_match(_candidates(assembly), scene)


def test_relations_and_the_rigid_fit():
    sizes = np.array([[0.06] * 3, [0.12, 0.12, 0.06]])
    stacked = np.array([[0.75, 0.0, 0.84], [0.75, 0.0, 0.78]])
    assert relations(stacked, sizes) == {(0, 1): "on"}
    assert relations(stacked + [[0.2, 0.0, -0.06], [0, 0, 0]], sizes) == {}
    a = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    turn = np.radians(30.0)
    b = a @ np.array([[np.cos(turn), np.sin(turn)], [-np.sin(turn), np.cos(turn)]]) + [0.5, -0.2]
    shift, angle, residual = rigid_fit(a, b)
    assert angle == pytest.approx(30.0) and residual == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(shift, b.mean(axis=0) - a.mean(axis=0))


def test_the_match_score_is_not_a_gate(synth, assembly):
    # A scene whose boxes all moved 30 cm (within the margin) matches, with a lower score.
    scene = [ObjectObservation(o.name, o.pose + np.r_[0.0, 0.0, 0, 0, 0, 0, 0], o.size) for o in synth.scene(0.0)]
    far = _moved(scene, shift=np.array([0.30, 0.0]), turn_deg=0.0)
    assert best_match(_candidates(assembly), far).score < best_match(_candidates(assembly), scene).score
