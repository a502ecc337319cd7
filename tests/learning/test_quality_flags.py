"""The quality report's flags: each class found where it was injected, with its window and size, and none on
clean demonstrations whose sessions start 25 cm apart (lfd/learning/quality_flags.py)."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.learning.quality_flags import KINDS, arm_flags, show_again
from tests.bench.quality_inject import inject

RATE = 50.0


def _demo(rng: np.random.Generator, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A person's 8 s reach-carry-place (a smooth 3-D curve) with a personal habit, timing and start offset."""
    duration = rng.uniform(7.5, 8.5)
    t = np.arange(int(duration * RATE)) / RATE
    s = t / t[-1]
    s = s + 0.03 * np.sin(2 * np.pi * s) * rng.uniform(-1, 1)  # own timing
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    pos = np.column_stack([0.5 * s, 0.2 * np.sin(np.pi * s), 0.15 * np.sin(2 * np.pi * s) ** 2])
    pos[:, 2] += rng.uniform(-0.01, 0.01) * np.sin(np.pi * s)  # carries a little higher or lower
    pos += offset + rng.normal(0, 1e-4, pos.shape)
    pose = np.column_stack([pos, np.zeros((len(t), 3)), np.ones(len(t))])
    grip = (s > 0.25) & (s < 0.75)
    return t, pose, grip


@pytest.fixture(scope="module")
def demos():
    rng = np.random.default_rng(3)
    offsets = [np.array([0.0, 0.0, 0.0]), [0.25, 0.0, 0.0], [0.0, 0.3, 0.0], [-0.2, 0.1, 0.02], [0.1, -0.25, 0.0]]
    return [_demo(rng, np.asarray(o, float)) for o in offsets]


@pytest.fixture(scope="module")
def dtw():
    return lfd.create("dtw", "numba")


def _flags(streams, dtw):
    return arm_flags([s[0] for s in streams], [s[1] for s in streams], [s[2] for s in streams], dtw)


def test_clean_demonstrations_from_sessions_25_cm_apart_are_not_flagged(demos, dtw):
    assert _flags(demos, dtw) == [[] for _ in demos]


@pytest.mark.parametrize(
    ("kind", "size", "where", "tolerance"),
    [
        ("detour", 0.05, 0.5, 0.015),
        ("pause", 1.0, 0.4, 0.25),
        ("wobble", 0.01, 0.5, 0.004),
        ("overshoot", 0.04, 0.5, 0.01),
        ("regrasp", 0.5, 0.5, 0.05),
    ],
)
def test_each_class_is_found_in_its_window_with_its_size(demos, dtw, kind, size, where, tolerance):
    changed, (lo, hi) = inject(demos[2], kind, size, where, np.random.default_rng(0))
    streams = [*demos[:2], changed, *demos[3:]]
    flags = _flags(streams, dtw)
    assert [f["kind"] for f in flags[2]] == [kind]
    (flag,) = flags[2]
    assert set(flag) == {"kind", "start_s", "end_s", "size"}
    overlap = min(hi, flag["end_s"]) - max(lo, flag["start_s"])
    assert overlap >= 0.5 * min(hi - lo, flag["end_s"] - flag["start_s"]), (flag, (lo, hi))
    assert flag["size"] == pytest.approx(size, abs=tolerance)
    assert all(not f for i, f in enumerate(flags) if i != 2)


def test_fewer_than_three_demonstrations_are_not_judged(demos, dtw):
    assert _flags(demos[:2], dtw) == [[], []]


def test_show_again_says_who_where_and_what():
    line = show_again("recording 3", "left", {"kind": "pause", "start_s": 4.2, "end_s": 5.1, "size": 0.9})
    assert line == "recording 3, left arm: show again from 4.2 s to 5.1 s (a pause of 0.9 s where the others move)"
    for kind in KINDS:
        flag = {"kind": kind, "start_s": 1, "end_s": 2, "size": 0.03}
        assert "show again from 1.0 s to 2.0 s (" in show_again("r", "right", flag)


def test_the_report_carries_flags_and_show_again_per_recording_and_arm(synth):
    from lfd.learning.arms import LearningStages, learn_arms
    from lfd.learning.quality import assess

    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper"),
        lfd.create("gmm", "numpy", n_components=6, random_state=0),
    )
    recs = [synth.recording(seed=s, name=f"demo{s}") for s in range(4)]
    report = assess(recs, learn_arms(recs, stages, 100), stages.dtw).report
    for name, arms in report.items():
        for arm, entry in arms.items():
            assert isinstance(entry["flags"], list) and len(entry["show_again"]) == len(entry["flags"])
            for flag, line in zip(entry["flags"], entry["show_again"], strict=True):
                assert set(flag) == {"kind", "start_s", "end_s", "size"} and flag["kind"] in KINDS
                assert line.startswith(f"{name}, {arm} arm: show again from ")


def test_the_printed_report_and_the_quality_figure_say_what_to_show_again(synth):
    from lfd.app.figures.quality import figure_quality
    from lfd.app.summary import RunSummary

    flag = {"kind": "pause", "start_s": 4.2, "end_s": 5.1, "size": 0.9}
    line = show_again("demo1", "left", flag)
    quality = {
        "demo0": {"left": {"rank": 1, "distance": 0.0, "selected": True, "suggestion": "nothing", "flags": []}},
        "demo1": {
            "left": {
                "rank": 2,
                "distance": 1.0,
                "selected": True,
                "suggestion": "nothing",
                "flags": [flag],
                "show_again": [line],
            }
        },
    }
    report = RunSummary(stage="learn", paths={}, quality=quality).report()
    assert f"  quality: {line}" in report.splitlines()
    result = synth.arm_results([synth.recording(seed=s, name=f"demo{s}") for s in range(2)])["left"]
    texts = [t.get_text() for t in figure_quality(quality, result).axes[0].texts]
    assert any("show again 4.2-5.1 s: pause (0.9 s)" in t for t in texts)
