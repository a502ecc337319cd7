"""The simulated cell's workspace (lfd_pybullet.reach): every default box is within reach, a far one is refused."""

from __future__ import annotations

import pytest

from lfd.errors import NoMatchError
from lfd.geometry import distinct_objects
from lfd.online.matching import best_match
from lfd.types import Candidate
from lfd_pybullet.layout import layout_from_params
from lfd_pybullet.reach import REACH_M, workspace
from lfd_pybullet.robots import ROBOTS


def test_every_robot_has_a_reach_and_the_default_boxes_are_within_it(synth, assembly):
    assert set(REACH_M) == set(ROBOTS)
    cand = [Candidate(assembly.name, 1, distinct_objects(assembly.objects, assembly.labels))]
    ur10 = workspace("ur10", layout_from_params())
    assert ur10["left"]["base"] == [0.0, 0.30, 0.95] and ur10["right"]["reach_m"] == 1.30
    assert best_match(cand, synth.scene(0.0), workspace=ur10).task == "assembly"


def test_a_box_beyond_the_ur5s_reach_is_refused(synth, assembly):
    cand = [Candidate(assembly.name, 1, distinct_objects(assembly.objects, assembly.labels))]
    scene = [synth.box("A"), synth.box("B", (0.85, -0.45)), synth.box("C")]
    with pytest.raises(
        NoMatchError, match=r"outside the robot's workspace: right_pick_1 \('B'\) .* the UR5 reaches 0\.85 m"
    ):
        best_match(cand, scene, workspace=workspace("ur5", layout_from_params()))


def test_the_pybullet_executor_declares_its_arms_workspace():
    import lfd

    ws = lfd.create("executor", "pybullet", robot="ur5").workspace()
    assert sorted(ws) == ["left", "right"] and ws["left"]["reach_m"] == 0.85 and ws["right"]["tool_m"] == 0.10
    assert lfd.create("executor", "dryrun").workspace() is None  # no robot model: nothing is checked
