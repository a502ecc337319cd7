"""Executor ``pybullet``: a real (headless) simulation of the synthetic assembly task."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import lfd

pytest.importorskip("pybullet")


@pytest.fixture(scope="module")
def executor():
    ex = lfd.create("executor", "pybullet", fps=2.0, width=64, height=48)
    yield ex
    ex.close()


@pytest.mark.slow
def test_adapted_execution_follows_moved_objects(executor, synth, assembly):
    calls: list[tuple[int, int]] = []
    report = executor.execute(assembly, synth.scene(0.04, 15.0, seed=3), progress=lambda *c: calls.append(c))
    assert report.success, (report.failed, report.details)
    # progress: controller ticks against an estimated total that is close, ending exactly at the total
    (total,) = {t for _, t in calls}
    assert calls[-1] == (total, total) and all(b[0] >= a[0] for a, b in itertools.pairwise(calls))
    assert 0.8 < calls[-2][0] / total < 1.0
    assert set(report.checks) == {
        "left_grasps_A",
        "A_on_C",
        "right_grasps_B",
        "B_next_to_C",
        "C_in_place",
        "left_retreated",
        "right_retreated",
        "nothing_dropped",
        "no_collision",
        "within_joint_limits",
        "within_step_limits",
    }
    assert report.frames is None and report.details["adapted"] is True
    assert (
        report.details["joint_limits"]["left"]["inside"] and report.details["joint_limits"]["left"]["margin_rad"] > 0.1
    )


@pytest.mark.slow
def test_plain_replay_misses_moved_objects(synth, assembly):
    ex = lfd.create("executor", "pybullet", adapt=False, render=False)
    try:
        report = ex.execute(assembly, synth.scene(0.06, seed=3))
    finally:
        ex.close()
    assert not report.success
    assert "left_grasps_A" in report.failed and "A_on_C" in report.failed


@pytest.mark.slow
def test_preview_renders_frames_and_tracks(executor, synth, assembly):
    report = executor.preview(assembly, synth.scene(0.0))
    n = len(report.frame_times)
    assert report.frames.shape == (n, 48, 64, 3) and report.frames.dtype == np.uint8
    assert report.frames.std() > 0  # a picture, not a blank
    assert set(report.arm_tracks) == {"left", "right"} and report.object_tracks["A"].shape == (n, 7)
    a = report.object_tracks["A"]
    assert a[-1, 2] > a[0, 2] + 0.05  # A ended up on C
    assert report.success == all(report.checks.values())
