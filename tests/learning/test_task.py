"""Task assembly (lfd/learning/task.py): the Task from the segmentation and the arms' results."""

from __future__ import annotations

import dataclasses

import pytest

import lfd
from lfd import __version__
from lfd.learning import task as task_module
from lfd.learning.task import assemble_task, why_no_task
from lfd.types import ArmModel


def test_the_task_carries_the_segmentation_and_the_models(synth):
    recs = [synth.recording(i) for i in range(3)]
    arms = synth.arm_results(recs, (0, 1))
    seg = lfd.create("segmenter", "gripper").segment(recs, arms)
    task = assemble_task("assembly", seg, arms, {"recordings": [r.name for r in recs]})
    assert (task.name, task.objects, task.actions, task.version) == ("assembly", seg.objects, seg.actions, 0)
    assert task.labels == seg.labels and task.action_points == seg.action_points
    assert task.provenance == {
        "recordings": [r.name for r in recs],
        "lfd_version": __version__,
        "arm_order": list(seg.arm_order),
    }
    assert task.arms == {arm: ArmModel(r.model, r.trajectory) for arm, r in arms.items()}
    # models are taken as they are; lfd 0.1's name of the function still works, and warns
    with pytest.warns(DeprecationWarning, match=r"task_from_segmentation is deprecated .* removed in lfd 0\.3\.0: use"):
        again = task_module.task_from_segmentation("assembly", seg, task.arms, task.provenance)
    assert again.arms == task.arms and again.provenance == task.provenance


def test_why_no_task_names_what_is_missing(synth):
    recs = [synth.recording(i) for i in range(2)]
    assert why_no_task(recs) is None
    assert "no perceived objects" in why_no_task([dataclasses.replace(recs[0], objects=()), recs[1]])
    no_gripper = [
        dataclasses.replace(r, arms={a: dataclasses.replace(s, gripper=None) for a, s in r.arms.items()}) for r in recs
    ]
    assert "no gripper events" in why_no_task(no_gripper)
