"""The simulated teachers' hand paths (pure numpy, no physics): style, re-timing, mistakes."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from lfd_pybullet.layout import goal_poses, layout_from_params
from lfd_pybullet.teacher import MISTAKES, arm_path, retime, sample_style

LAYOUT = layout_from_params()
RATE = 125.0


def hand(style, arm="left", seed=0):
    """(pose (n, 7), grip (n,)) of one arm's hand for ``style``, deterministic in ``seed``."""
    box = "A" if arm == "left" else "B"
    rng = np.random.default_rng(seed)
    path, events, noisy = arm_path(
        style, arm, LAYOUT.home[arm], LAYOUT.poses()[box], LAYOUT.box(box).size, goal_poses(LAYOUT)[box], rng
    )
    return retime(path, events, noisy, style, RATE, rng)


def clean_style(seed=0):
    return sample_style(np.random.default_rng(seed), mistake_probability=0.0)


def test_styles_are_seeded_and_personal():
    a, b, a2 = (sample_style(np.random.default_rng(s), 0.3) for s in (1, 2, 1))
    assert a == a2
    assert a != b
    meta = a.to_meta()  # Recording.meta["style"]: plain JSON data (a numpy value would not read back the same)
    assert json.loads(json.dumps(meta, allow_nan=False)) == meta
    assert type(meta["speed"]) is float and type(meta["retime_hz"]) is list and type(meta["grasp_offset"]) is dict


def test_mistake_probability_decides_whether_a_teacher_errs():
    erred = [sample_style(np.random.default_rng(s), 0.3).mistake is not None for s in range(400)]
    assert 0.2 < np.mean(erred) < 0.4
    assert all(sample_style(np.random.default_rng(s), 0.0).mistake is None for s in range(50))
    always = [sample_style(np.random.default_rng(s), 1.0) for s in range(50)]
    assert {s.mistake for s in always} == set(MISTAKES)
    assert {s.mistake_arm for s in always} == {"left", "right"}


def test_hand_path_is_smooth_and_hits_the_box_top_when_switching_on():
    style = clean_style()
    pose, grip = hand(style)
    step = np.linalg.norm(np.diff(pose[:, :3], axis=0), axis=1)
    assert step.max() < 0.02  # < 2.5 m/s at 125 Hz, a hand not a jump
    assert np.allclose(np.linalg.norm(pose[:, 3:], axis=1), 1.0)
    edges = np.flatnonzero(np.diff(grip.astype(int)))
    assert len(edges) == 2 and grip[edges[0] + 1] and not grip[edges[1] + 1]
    box = LAYOUT.poses()["A"]
    on_at = pose[edges[0] + 1, :3]
    assert abs(on_at[2] - (box[2] + LAYOUT.box("A").size[2] / 2)) < 0.004
    assert np.linalg.norm(on_at[:2] - box[:2]) < 0.012
    off_at = pose[edges[1] + 1, :3]
    goal = goal_poses(LAYOUT)["A"]
    assert np.linalg.norm(off_at[:2] - goal[:2]) < 0.03
    assert np.linalg.norm(pose[-1, :3] - LAYOUT.home["left"][:3]) < 0.05  # retreated


def test_speed_changes_the_length_of_a_recording():
    style = clean_style()
    slow, fast = replace(style, speed=0.8), replace(style, speed=1.25)
    n_slow, n_fast = len(hand(slow)[0]), len(hand(fast)[0])
    assert n_slow > 1.3 * n_fast


def test_tremor_is_band_limited_hand_noise():
    style = clean_style()
    calm, shaky = replace(style, tremor_mm=0.0), replace(style, tremor_mm=2.0)
    diff = hand(shaky)[0][:, :3] - hand(calm)[0][:, :3]
    assert diff.std(axis=0) == pytest.approx([0.002] * 3, rel=0.05)
    spectrum = np.abs(np.fft.rfft(diff[:, 0]))
    freq = np.fft.rfftfreq(len(diff), 1 / RATE)
    assert spectrum[(freq < 5) | (freq > 13)].max() < 1e-6 * spectrum.max()


def test_hesitations_add_time():
    style = replace(clean_style(), hesitations=[])
    paused = replace(style, hesitations=[1.0, 1.0, 1.0])
    lengths = [len(hand(paused, seed=s)[0]) - len(hand(style, seed=s)[0]) for s in range(4)]
    assert max(lengths) > 100 and min(lengths) >= 0


def with_mistake(kind, arm="left"):
    return replace(clean_style(), mistake=kind, mistake_arm=arm)


def test_regrasp_switches_the_vacuum_twice_on_the_erring_arm_only():
    rising = lambda grip: int(np.count_nonzero(np.diff(grip.astype(int)) == 1))  # noqa: E731
    falling = lambda grip: int(np.count_nonzero(np.diff(grip.astype(int)) == -1))  # noqa: E731
    style = with_mistake("regrasp", arm="right")
    right, left = hand(style, arm="right")[1], hand(style, arm="left")[1]
    assert (rising(right), falling(right)) == (2, 2)
    assert (rising(left), falling(left)) == (1, 1)


def test_detour_swings_away_from_the_direct_carry():
    goal = goal_poses(LAYOUT)["A"][:2]
    start = LAYOUT.poses()["A"][:2]
    line = (goal - start) / np.linalg.norm(goal - start)

    def off_line(style):  # horizontal distance from the straight line box -> goal while carrying
        pose, grip = hand(style)
        rel = pose[grip, :2] - start
        return np.abs(rel[:, 0] * line[1] - rel[:, 1] * line[0]).max()

    assert off_line(with_mistake("detour")) > off_line(clean_style()) + 0.1


def test_overshoot_passes_the_goal():
    goal_y = goal_poses(LAYOUT)["A"][1]  # the left arm carries A towards -y

    def furthest(style):
        pose, grip = hand(style)
        return (pose[grip, 1] - goal_y).min()

    assert furthest(with_mistake("overshoot")) < furthest(clean_style()) - 0.04


def test_jerky_segment_shakes_the_carry():
    clean, jerky = hand(clean_style())[0], hand(with_mistake("jerky"))[0]
    assert len(clean) == len(jerky)
    diff = np.linalg.norm(jerky[:, :3] - clean[:, :3], axis=1)
    assert diff.max() > 0.005
    assert diff[: len(diff) // 10].max() < 1e-9  # the approach is untouched
