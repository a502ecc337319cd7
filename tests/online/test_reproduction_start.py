"""The online reproduction from the robot's current pose, and a task-parameterised model in the scene's frames."""

from __future__ import annotations

import dataclasses

import numpy as np

import lfd.learning.tp as tp
from lfd.learning.tp import FramedMixture
from lfd.online.matching import assign
from lfd.online.reproduction import keyframes, reproduce
from lfd.online.start import start_from


def test_the_reproduction_starts_at_the_robots_pose_and_keeps_the_action_points(synth, assembly):
    scene = synth.scene(0.2, 45.0, seed=1)
    objects = assign(assembly, scene)
    plain = reproduce(assembly, objects)
    start = plain.pose["left"][0] + np.r_[0.05, -0.03, 0.02, 0.0, 0.0, 0.0, 0.0]
    moved = reproduce(assembly, objects, start={"left": start})
    np.testing.assert_allclose(moved.pose["left"][0], start, atol=1e-12)
    first_action = keyframes(assembly, "left", None)[1].index
    np.testing.assert_allclose(moved.pose["left"][first_action:], plain.pose["left"][first_action:], atol=1e-12)
    np.testing.assert_array_equal(moved.pose["right"], plain.pose["right"])  # no start given: as learned


def test_start_from_turns_the_start_and_fades_out():
    pose = np.tile([0.4, 0.5, 1.1, 1.0, 0.0, 0.0, 0.0], (11, 1))
    start = np.r_[0.5, 0.5, 1.1, 0.0, 0.0, np.sin(0.1), np.cos(0.1)]  # turned 0.2 rad about z, 10 cm off
    out = start_from(pose, start, 2, 8)
    np.testing.assert_allclose(out[:3, :3], np.tile(start[:3], (3, 1)))
    np.testing.assert_allclose(np.abs(out[0, 3:] @ (start[3:] / np.linalg.norm(start[3:]))), 1.0, atol=1e-9)
    np.testing.assert_allclose(out[8:], pose[8:], atol=1e-12)
    assert np.all(np.diff(out[2:9, 0]) <= 1e-12)  # monotone fade from the start back onto the learned path


def test_a_task_parameterised_model_is_reproduced_in_the_scenes_frames(synth, assembly, monkeypatch):
    calls = []

    def fake(model, t, start, objects, points, arm="arm"):
        calls.append((start, sorted(objects), len(points)))
        pose = np.tile([0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], (len(t), 1))
        return dataclasses.replace(assembly.arms["left"].trajectory, pose=pose)

    monkeypatch.setattr(tp, "reproduce_in_scene", fake)
    arm = assembly.arms["left"]
    framed = FramedMixture(
        arm.model.priors, arm.model.means, arm.model.covariances, frame_names=("start", "left_pick_1")
    )
    task = dataclasses.replace(assembly, arms={**assembly.arms, "left": dataclasses.replace(arm, model=framed)})
    start = arm.trajectory.pose[0]
    out = reproduce(task, assign(task, synth.scene(0.1, seed=2)), start={"left": start})
    assert calls == [(start, ["left_pick_1", "left_place_1", "right_pick_1", "right_place_1"], 1)]
    np.testing.assert_allclose(out.pose["left"][:, 0], 0.5)
    assert not np.allclose(out.pose["right"][:, 0], 0.5)  # the other arm's plain mixture: adapted as before
