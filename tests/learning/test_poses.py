"""Poses as the learning steps need them (lfd/learning/poses.py), and the reproduction error."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import quaternion as quat
from lfd.learning.poses import prepare_poses, reproduction_error
from lfd.types import Selection


def turning(n: int, flip_from: int | None = None, sign: float = 1.0) -> np.ndarray:
    """(n, 7) poses turning about z by up to 90 degrees; quaternion signs flipped from ``flip_from`` on."""
    half = np.linspace(0.0, np.pi / 4, n)
    q = sign * np.column_stack([np.zeros(n), np.zeros(n), np.sin(half), np.cos(half)])
    if flip_from is not None:
        q[flip_from:] *= -1.0
    return np.column_stack([np.linspace(0, 1, n), np.zeros(n), np.ones(n), q])


def test_quaternions_become_continuous_and_share_one_hemisphere():
    raw = [turning(20, flip_from=7), turning(15, sign=-1.0), 2.0 * turning(10)]  # a jump, the other sign, not unit
    out = prepare_poses(raw)
    assert [p.shape for p in out] == [(20, 7), (15, 7), (10, 7)]
    for pose, before in zip(out, raw):
        np.testing.assert_array_equal(pose[:, :3], before[:, :3])  # positions untouched
        np.testing.assert_allclose(np.linalg.norm(pose[:, 3:], axis=1), 1.0)
        assert (np.sum(pose[1:, 3:] * pose[:-1, 3:], axis=1) > 0).all()  # no sign jump between samples
        assert np.sum(pose[0, 3:] * out[0][0, 3:]) > 0  # the first series' hemisphere
        assert quat.angle_deg(pose[:, 3:], quat.normalize(before[:, 3:])).max() < 1e-6  # the same rotations


def test_reproduction_error_of_a_trajectory_against_the_aligned_demos():
    t = np.linspace(0.0, 1.0, 11)
    demo = turning(11)
    aligned = np.stack([demo, demo + np.r_[0.0, 0.0, 0.003, 0, 0, 0, 0]])  # the partner 3 mm higher
    sel = Selection(
        distances=np.zeros((2, 2, 7)),
        similarity=np.zeros(2),
        reference=0,
        partners=(1,),
        path=np.stack([np.arange(11)] * 2, 1),
        aligned=aligned,
        t=t,
    )
    assert reproduction_error(sel, lambda times: demo) == pytest.approx((0.003 / np.sqrt(2), 0.0), abs=1e-9)
    other_sign = np.column_stack([demo[:, :3], -demo[:, 3:]])  # -q is the same rotation
    pos, deg = reproduction_error(sel, lambda times: other_sign)
    assert pos == pytest.approx(0.003 / np.sqrt(2)) and deg == pytest.approx(0.0, abs=1e-6)
    tilted = np.column_stack([demo[:, :3], np.tile([np.sin(np.pi / 36), 0.0, 0.0, np.cos(np.pi / 36)], (11, 1))])
    assert reproduction_error(sel, lambda times: tilted)[1] > 5.0  # 10 degrees about x, then up to 90 about z


def test_prepare_poses_reports_its_repairs(caplog):
    import logging

    from lfd.checks import counting_repairs

    q = np.tile([0.0, 0.0, 0.6, 0.8], (10, 1))
    q[5:] *= -1  # the same rotation, the other sign
    q[0] *= 1.02  # near-unit: renormalised
    pose = np.hstack([np.zeros((10, 3)), q])
    with caplog.at_level(logging.INFO, logger="lfd.repairs"), counting_repairs() as counts:
        out = prepare_poses([pose, -pose], "arm 'left'")
    assert counts == {"quaternion_sign_flips": 10, "quaternions_renormalised": 2}  # 5 in each series
    assert np.allclose(out[0][:, 3:], [0.0, 0.0, 0.6, 0.8]) and np.allclose(out[1][:, 3:], [0.0, 0.0, 0.6, 0.8])
    assert "repaired arm 'left': 10 quaternion sign flips" in caplog.text
    with counting_repairs() as none:
        prepare_poses([np.hstack([np.zeros((4, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))])])
    assert none == {}
