"""The ``sim`` source with the real pybullet simulation: physical plausibility of what is recorded."""

from __future__ import annotations

import json

import numpy as np
import pytest

import lfd
from lfd.checks import check_recordings
from lfd.errors import ParameterError
from lfd_pybullet.layout import DEFAULT_OBJECTS, layout_from_params
from lfd_pybullet.source import SimSource
from lfd_pybullet.teacher import sample_style

LAYOUT = layout_from_params()
TABLE = LAYOUT.table_height


@pytest.fixture(scope="module")
def clean():
    """Two mistake-free teachers (seed 1)."""
    return lfd.create("source", "sim", n_teachers=2, mistake_probability=0.0, seed=1).load()


def edges(stream):
    """Sample indices where the vacuum switches on and off."""
    d = np.diff(stream.gripper.astype(int))
    return np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1


@pytest.mark.slow
def test_recordings_have_both_arms_joints_objects_and_meta(clean):
    check_recordings(clean)
    assert [r.name for r in clean] == ["sim-teacher-0", "sim-teacher-1"]
    for rec in clean:
        assert set(rec.arms) == {"left", "right"}
        for stream in rec.arms.values():
            assert stream.joints.shape == (len(stream), 6)
            assert np.array_equal(stream.t, rec.arms["left"].t)  # one robot clock for both arms
        assert [o.name for o in rec.objects] == ["A", "B", "C"]
        json.dumps(rec.meta)  # goes into MCAP metadata
        assert rec.meta["robot"] == "ur10" and rec.meta["mistake"] is None and rec.meta["seed"] == 1


def test_time_is_the_controller_clock(clean):
    for rec in clean:
        t = rec.arms["left"].t
        assert t[0] == 0.0 and np.all(np.diff(t) > 0)
        assert np.allclose(np.diff(t), 1 / 125)


def test_poses_are_continuous_with_unit_quaternions(clean):
    for rec in clean:
        for stream in rec.arms.values():
            step = np.linalg.norm(np.diff(stream.pose[:, :3], axis=0), axis=1)
            assert step.max() < 0.015  # no jumps: < ~1.9 m/s at 125 Hz
            q = stream.pose[:, 3:]
            assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
            assert np.einsum("ij,ij->i", q[1:], q[:-1]).min() > 0.99  # no sign flips


def test_teachers_differ_in_length_and_path(clean):
    a, b = (r.arms["left"] for r in clean)
    assert len(a) != len(b)
    assert clean[0].meta["style"]["speed"] != clean[1].meta["style"]["speed"]


def test_objects_are_perceived_near_their_resting_poses(clean):
    for rec in clean:
        for obj in rec.objects:
            spec = LAYOUT.box(obj.name)
            true = np.r_[spec.position, TABLE + spec.size[2] / 2]
            err = np.linalg.norm(obj.pose[:3] - true)
            assert 0 < err < 0.012  # camera noise: 2 mm std per axis
            assert np.abs(obj.size - spec.size).max() < 0.01


def test_gripper_switches_once_per_arm_at_the_grasp_and_the_release(clean):
    for rec in clean:
        boxes = {o.name: o for o in rec.objects}
        for arm, box in (("left", "A"), ("right", "B")):
            stream = rec.arms[arm]
            on, off = edges(stream)
            assert len(on) == 1 and len(off) == 1 and on[0] < off[0]
            at_grasp = stream.pose[on[0], :3]
            top = TABLE + LAYOUT.box(box).size[2]
            assert at_grasp[2] == pytest.approx(top, abs=0.006)
            assert np.linalg.norm(at_grasp[:2] - boxes[box].pose[:2]) < 0.02
            at_release = stream.pose[off[0], :3]
            c = boxes["C"].pose
            if arm == "left":  # A's top on C's top
                assert at_release[2] == pytest.approx(TABLE + 0.06 + 0.06, abs=0.01)
                assert np.linalg.norm(at_release[:2] - c[:2]) < 0.03
            else:  # B beside C, on the table
                assert at_release[2] == pytest.approx(top, abs=0.01)
                assert at_release[1] < c[1] - 0.08
        left_off, right_on = edges(rec.arms["left"])[1][0], edges(rec.arms["right"])[0][0]
        assert left_off < right_on  # paper order: actions 1-3 (left) before 4-6 (right)
        assert rec.meta["grasped"] == {"left": ["A"], "right": ["B"]}


def test_the_task_is_done_physically_by_a_mistake_free_teacher(clean):
    for rec in clean:
        final = {k: np.asarray(v) for k, v in rec.meta["final_objects"].items()}
        a, b, c = final["A"], final["B"], final["C"]
        assert a[2] == pytest.approx(c[2] + 0.06, abs=0.005)  # A stands on C
        assert np.linalg.norm(a[:2] - c[:2]) < 0.03
        assert b[2] == pytest.approx(TABLE + 0.03, abs=0.005)  # B on the table,
        assert b[1] == pytest.approx(c[1] - 0.12, abs=0.03)  # next to C on the right arm's side
        assert abs(b[0] - c[0]) < 0.03
        assert all(rec.meta["checks"].values())


def test_same_seed_same_teachers_and_start_numbers_new_teachers(clean):
    again = SimSource(n_teachers=1, mistake_probability=0.0, seed=1).load(start=1)[0]
    assert again.name == "sim-teacher-1" and again.meta["teacher_index"] == 1
    assert again.meta["style"] == clean[1].meta["style"]
    for arm in ("left", "right"):
        x, y = again.arms[arm], clean[1].arms[arm]
        assert np.array_equal(x.gripper, y.gripper)
        # the physics carries sub-micrometre round-off from the teachers simulated before
        assert np.allclose(x.pose, y.pose, atol=1e-5)
    assert all(np.array_equal(o.pose, p.pose) for o, p in zip(again.objects, clean[1].objects))
    assert again.meta["style"] != clean[0].meta["style"]


def test_meta_marks_a_mistake_and_the_recording_shows_it():
    seed = next(s for s in range(100) if sample_style(np.random.default_rng([s, 0]), 1.0).mistake == "regrasp")
    rec = SimSource(n_teachers=1, mistake_probability=1.0, seed=seed).load()[0]
    arm = rec.meta["mistake_arm"]
    assert rec.meta["mistake"] == "regrasp" and arm in ("left", "right")
    on, off = edges(rec.arms[arm])
    assert len(on) == 2 and len(off) == 2  # grasp, lose it, grasp again, release
    other = "right" if arm == "left" else "left"
    assert [len(e) for e in edges(rec.arms[other])] == [1, 1]
    assert rec.meta["grasped"][arm] == ["A" if arm == "left" else "B"] * 2


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"n_teachers": 0}, r"The 'n_teachers' parameter of SimSource must be an int in \[1, inf\). Got 0"),
        ({"robot": "ur3"}, r"The 'robot' parameter of SimSource must be one of 'ur10', 'ur5', 'kuka_iiwa'. Got 'ur3'"),
        ({"mistake_probability": 1.5}, r"'mistake_probability' parameter of SimSource must be a float in \[0, 1\]"),
        (
            {"objects": {"A": DEFAULT_OBJECTS["A"], "B": DEFAULT_OBJECTS["B"]}},
            r"must describe the boxes 'A', 'B' and 'C'.*received \['A', 'B'\]. Add the missing boxes",
        ),
        (
            {"objects": {**DEFAULT_OBJECTS, "C": {"size": [0.1, 0.1, 0.1], "position": [0.7, 0.0]}}},
            r"malformed entry 'C': expected the keys .*missing \['yaw_deg', 'mass'\]",
        ),
        (
            {"objects": {**DEFAULT_OBJECTS, "C": {**DEFAULT_OBJECTS["C"], "mass": -1.0}}},
            r"invalid box 'C': expected a positive size.*mass -1.0. Fix that entry",
        ),
    ],
)
def test_bad_parameters_are_reported_before_simulating(params, match):
    with pytest.raises(ParameterError, match=match):
        SimSource(**params).load()
