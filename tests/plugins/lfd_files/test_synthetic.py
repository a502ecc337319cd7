"""The deterministic synthetic source."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError
from lfd.quaternion import angle_deg


def make(**params):
    return lfd.create("source", "synthetic", **params)


def test_defaults_give_six_valid_recordings_with_one_outlier():
    recs = make().load()
    assert len(recs) == 6
    assert sum(r.meta["outlier"] for r in recs) == 1
    lengths = [len(r.arms["left"]) for r in recs]
    assert all(225 <= n <= 375 for n in lengths) and len(set(lengths)) > 1
    for r in recs:
        stream = r.arms["left"]
        assert list(r.arms) == ["left"]
        np.testing.assert_allclose(np.diff(stream.t), 0.01)
        np.testing.assert_allclose(np.linalg.norm(stream.pose[:, 3:], axis=1), 1.0)
        assert (np.einsum("ij,ij->i", stream.pose[1:, 3:], stream.pose[:-1, 3:]) > 0).all()


def test_same_seed_same_recordings_other_seed_others():
    a, b, c = make(seed=3).load(), make(seed=3).load(seed=99, start=7), make(seed=4).load()
    assert [r.name for r in a] == [r.name for r in b]
    for ra, rb in zip(a, b):
        np.testing.assert_array_equal(ra.arms["left"].pose, rb.arms["left"].pose)
        np.testing.assert_array_equal(ra.arms["left"].gripper, rb.arms["left"].gripper)
        assert ra.meta == rb.meta
    assert any(
        len(ra.arms["left"]) != len(rc.arms["left"])
        or not np.allclose(ra.arms["left"].pose[:10], rc.arms["left"].pose[:10])
        for ra, rc in zip(a, c)
    )


def test_one_grasp_and_one_release_at_corresponding_places():
    recs = make(n_outliers=0, noise=0.0).load()
    grasp_points = []
    for r in recs:
        g = r.arms["left"].gripper
        events = np.flatnonzero(g[1:] != g[:-1]) + 1
        assert len(events) == 2 and g[events[0]] and not g[events[1]]
        grasp_points.append(r.arms["left"].pose[events[0], :3])
    # re-timed differently, but every recording grasps at the same place: the pick box
    pick = next(o for o in recs[0].objects if o.name == "A")
    np.testing.assert_allclose(np.array(grasp_points)[:, :2], np.tile(pick.pose[:2], (len(recs), 1)), atol=0.01)


def test_recordings_are_re_timed_versions_of_one_motion():
    recs = make(n_outliers=0, noise=0.0, n_samples=200).load()
    starts = np.array([r.arms["left"].pose[0] for r in recs])
    ends = np.array([r.arms["left"].pose[-1] for r in recs])
    np.testing.assert_allclose(starts, np.tile(starts[0], (len(recs), 1)), atol=1e-12)
    np.testing.assert_allclose(ends, np.tile(ends[0], (len(recs), 1)), atol=1e-12)
    # the same path at different speeds: the halfway sample differs between recordings
    mids = np.array([r.arms["left"].pose[len(r.arms["left"]) // 2, :3] for r in recs])
    assert np.ptp(mids, axis=0).max() > 0.01
    assert angle_deg(starts[0, 3:], recs[0].arms["left"].pose[len(recs[0].arms["left"]) // 2, 3:]) > 5.0


def test_outliers_take_a_clearly_different_path():
    recs = make(n_recordings=6, n_outliers=2, seed=1).load()
    outliers = [r for r in recs if r.meta["outlier"]]
    regular = [r for r in recs if not r.meta["outlier"]]
    assert len(outliers) == 2

    def highest(r):
        return r.arms["left"].pose[:, 2].max()

    assert min(highest(r) for r in outliers) > max(highest(r) for r in regular) + 0.05  # 0.2 m up, mid-approach


def test_noise_is_the_requested_size():
    clean, noisy = make(noise=0.0, seed=2).load(), make(noise=0.01, seed=2).load()
    diff = noisy[0].arms["left"].pose[:, :3] - clean[0].arms["left"].pose[:, :3]
    assert 0.007 < diff.std() < 0.013


def test_two_arms_and_their_objects():
    recs = make(arms=["left", "right"]).load()
    assert all(set(r.arms) == {"left", "right"} for r in recs)
    left, right = recs[0].arms["left"], recs[0].arms["right"]
    assert len(left) == len(right)
    assert (left.pose[:, 1] > 0).mean() > 0.9 and (right.pose[:, 1] < 0).mean() > 0.9  # mirrored sides
    assert [o.name for o in recs[0].objects] == ["A", "C", "B", "D"]
    assert {o.name for o in make().load()[0].objects} == {"A", "C"}


@pytest.mark.parametrize(
    ("params", "text"),
    [
        (
            {"arms": ["left", "middle"]},
            r"'arms' parameter of SyntheticSource must be a non-empty list of distinct arms.*'middle'",
        ),
        ({"arms": []}, r"'arms' parameter of SyntheticSource must be a non-empty list"),
        (
            {"n_outliers": 3, "n_recordings": 3},
            r"'n_outliers' parameter of SyntheticSource must be smaller than n_recordings=3.*Got 3",
        ),
        ({"n_samples": 4}, r"'n_samples' parameter of SyntheticSource must be an int in \[8, inf\)"),
        ({"noise": -0.1}, r"'noise' parameter of SyntheticSource must be a float in \[0, inf\)"),
    ],
)
def test_bad_parameters(params, text):
    with pytest.raises(ParameterError, match=text):
        make(**params).load()
