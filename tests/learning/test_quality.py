"""The demonstration quality report finds the recording that strays, the one that regrasped, the one that shook."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import lfd
from lfd.learning.arms import LearningStages, learn_arms
from lfd.learning.quality import assess

KEYS = {"rank", "distance", "selected", "why", "worst_window_s", "suggestion"}


@pytest.fixture(scope="module")
def stages():
    return LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper"),
        lfd.create("gmm", "numpy", n_components=6, random_state=0),
    )


def _with_left(rec, **changes):
    stream = dataclasses.replace(rec.arms["left"], **changes)
    return dataclasses.replace(rec, arms={**rec.arms, "left": stream})


def report_for(recs, stages):
    return assess(recs, learn_arms(recs, stages, 100), stages.dtw).report


def test_a_raised_carry_is_named_with_its_window_and_direction(synth, stages):
    recs = [synth.recording(seed=s, name=f"demo{s}") for s in range(5)]
    bad = recs[3].arms["left"]
    closed = np.flatnonzero(bad.gripper)
    pose = bad.pose.copy()
    u = np.linspace(0, 1, len(closed))
    pose[closed, 2] += 0.12 * np.sin(np.pi * u) ** 2  # carried 12 cm too high
    recs[3] = _with_left(recs[3], pose=pose)
    report = report_for(recs, stages)
    assert set(report) == {r.name for r in recs} and all(set(report[n]["left"]) >= KEYS for n in report)
    entry = report["demo3"]["left"]
    assert entry["suggestion"].startswith("show the carry of the left arm again") and "higher" in entry["suggestion"]
    lo, hi = entry["worst_window_s"]
    t = bad.t - bad.t[0]
    assert t[closed[0]] - 0.5 <= lo < hi <= t[closed[-1]] + 0.5 and entry["worst_deviation_m"] > 0.08
    assert not entry["selected"] and entry["rank"] == 5
    ref = next(e["left"] for e in report.values() if e["left"]["rank"] == 1)
    assert ref["selected"] and ref["suggestion"] == "nothing to redo (the reference)"
    assert sum(e["left"]["suggestion"].startswith("show") for e in report.values()) == 1  # the others are fine


def test_a_regrasp_and_a_shaking_hand_are_named(synth, stages):
    recs = [synth.recording(seed=s, name=f"demo{s}") for s in range(5)]
    g = recs[1].arms["left"].gripper.copy()
    closed = np.flatnonzero(g)
    g[closed[5] : closed[5] + 6] = False  # lets go for a moment and grasps again
    recs[1] = _with_left(recs[1], gripper=g)
    pose = recs[2].arms["left"].pose.copy()
    rng = np.random.default_rng(0)
    pose[100:160, :3] += rng.normal(0, 0.02, (60, 3))  # 2 cm of shaking for 3 s
    recs[2] = _with_left(recs[2], pose=pose)
    report = report_for(recs, stages)
    assert "let go and grasped again" in report["demo1"]["left"]["suggestion"]
    assert "shakes" in report["demo2"]["left"]["suggestion"]
    assert not any(report[f"demo{k}"]["left"]["suggestion"].startswith("show") for k in (0, 3, 4))
