"""Scene matching: optimal assignment, tolerances, score, and the no-match messages."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lfd.errors import NoMatchError
from lfd.geometry import distinct_objects
from lfd.online.matching import assign, best_match, score_candidates
from lfd.types import Candidate


def _candidates(*tasks):
    return [Candidate(t.name, 1, distinct_objects(t.objects, t.labels)) for t in tasks]


def test_distinct_objects_use_the_segmenter_labels(assembly):
    objs = distinct_objects(assembly.objects, assembly.labels)
    assert sorted((o.perceived, o.labels) for o in objs) == [
        ("A", ("left_pick_1",)),
        ("B", ("right_pick_1",)),
        ("C", ("left_place_1", "right_place_1")),
    ]


def test_distinct_objects_without_labels_group_by_geometry(assembly):
    bare = dataclasses.replace(assembly, labels={})
    groups = sorted(o.labels for o in distinct_objects(bare.objects, bare.labels))
    # C was perceived in the left and the right arm's reference recordings (different teachers).
    assert groups == [("left_pick_1",), ("left_place_1", "right_place_1"), ("right_pick_1",)]


def test_the_demonstrated_scene_matches_with_a_high_score(synth, assembly):
    result = best_match(_candidates(assembly), synth.scene(0.0))
    assert result.task == "assembly" and result.score > 0.9
    assert result.assignment["left_place_1"] == result.assignment["right_place_1"] == "C"


def test_moved_objects_still_match_with_a_lower_score(synth, assembly):
    near = best_match(_candidates(assembly), synth.scene(0.0)).score
    moved = best_match(_candidates(assembly), synth.scene(0.05, 20.0, seed=1)).score
    assert 0.0 < moved < near <= 1.0


def test_the_best_of_several_tasks_wins(synth, assembly):
    tower = synth.simple_task("tower", [synth.box("A"), synth.box("C")])  # explains only part of the scene
    elsewhere = synth.simple_task("elsewhere", [synth.box(n, (0.3, 0.1 * i)) for i, n in enumerate("ABC")])
    scores = score_candidates(_candidates(tower, elsewhere, assembly), synth.scene(0.01, seed=2))
    assert [s.name for s in scores][:2] == ["assembly", "tower"]
    assert scores[0].score > scores[1].score > 0.0
    assert not scores[2].matched and scores[2].score == 0.0


def test_an_extra_scene_object_lowers_the_score(synth, assembly):
    scene = synth.scene(0.0)
    extra = scene + (dataclasses.replace(synth.box("A", (0.9, 0.4)), name="D"),)
    full, more = (best_match(_candidates(assembly), s).score for s in (scene, extra))
    assert more == pytest.approx(full * 3 / 4)


def test_a_size_mismatch_is_named(synth, assembly):
    scene = list(synth.scene(0.0))
    scene[1] = dataclasses.replace(scene[1], size=scene[1].size + [0.03, 0.0, 0.0])  # B is 3 cm longer
    with pytest.raises(
        NoMatchError,
        match=r"Nearest candidates: 'assembly' v1: right_pick_1 \(B, size "
        r"0\.080x0\.080x0\.060 m\) vs scene object 'B' differs in size by "
        r"0\.030 m \(size_tolerance_m=0\.01\)",
    ):
        best_match(_candidates(assembly), scene)


def test_a_position_beyond_an_explicit_tolerance_is_named(synth, assembly):
    # Issue 25: the position is a score by default, not a gate; a position_tolerance_m given still gates.
    scene = [synth.box("A", (0.65, 0.55)), synth.box("B"), synth.box("C")]  # A 25 cm off
    with pytest.raises(
        NoMatchError,
        match=r"left_pick_1 \(A, .*\) vs scene object 'A' differs in position by "
        r"0\.25\d m \(position_tolerance_m=0\.1\)",
    ):
        best_match(_candidates(assembly), scene, position_tolerance_m=0.1)
    # Within a wider tolerance it matches, and without one too, with a lower score.
    assert best_match(_candidates(assembly), scene, position_tolerance_m=0.3).task == "assembly"
    moved = best_match(_candidates(assembly), scene).score
    assert 0.0 < moved < best_match(_candidates(assembly), synth.scene(0.0)).score


def test_a_missing_object_is_named(synth, assembly):
    scene = [synth.box("A"), synth.box("C")]
    with pytest.raises(
        NoMatchError,
        match=r"the task needs 3 objects, the scene has 2, right_pick_1 \(B, size "
        r"0\.080x0\.080x0\.060 m\) is missing from the scene",
    ):
        best_match(_candidates(assembly), scene)


def test_empty_library_and_empty_scene(synth, assembly):
    with pytest.raises(NoMatchError, match=r"expected at least one task in the library, received an empty library"):
        best_match([], synth.scene(0.0))
    with pytest.raises(NoMatchError, match=r"expected perceived objects, received none"):
        best_match(_candidates(assembly), [])


def test_assign_follows_objects_anywhere_and_breaks_size_ties_by_position(synth):
    twins = synth.simple_task("twins", [synth.box("A", (0.5, 0.2)), synth.box("A", (0.5, -0.2))])
    twins = dataclasses.replace(
        twins,
        objects=(
            dataclasses.replace(twins.objects[0], name="first"),
            dataclasses.replace(twins.objects[1], name="second"),
        ),
    )
    scene = [
        dataclasses.replace(synth.box("A", (0.9, -0.3)), name="right_one"),
        dataclasses.replace(synth.box("A", (0.9, 0.3)), name="left_one"),
    ]
    got = assign(twins, scene)
    assert {k: v.name for k, v in got.items()} == {"first": "left_one", "second": "right_one"}
    np.testing.assert_array_equal(got["first"].pose, scene[1].pose)
