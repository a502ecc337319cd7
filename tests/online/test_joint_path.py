"""The pieces of a planned part: the held box's tilt, and timing a joint path within the limits."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import quaternion as quat
from lfd.online.joint_path import limit_ratio, segment_times, tilt_deg, time_path

DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # the tool pointing down (x turned half a turn)


def test_the_tilt_is_the_turn_of_the_boxs_up_axis_from_its_grasp():
    about_z = quat.multiply(quat.from_axis_angle([0, 0, 1], 1.0), DOWN)  # turning about the vertical: no tilt
    about_x = quat.multiply(quat.from_axis_angle([1, 0, 0], np.radians(95)), DOWN)  # a wrist flip's tip
    got = tilt_deg(np.stack([DOWN, about_z, about_x]), DOWN)
    np.testing.assert_allclose(got, [0.0, 0.0, 95.0], atol=1e-6)


def test_a_timed_path_passes_every_waypoint_at_rest_and_keeps_the_limits():
    w = np.array([[0.0, 0.0], [1.0, 0.5], [1.0, -0.5], [0.2, 0.0]])
    v, a = np.array([2.0, 3.0]), np.array([5.0, 5.0])
    need = segment_times(w, v, a)
    assert need.shape == (3,) and (need > 0).all()
    duration = float(need.sum()) * 1.25
    assert limit_ratio(w, duration, v, a) == pytest.approx(0.8, rel=0.02)  # finite differences at 125 Hz
    t = np.linspace(0.0, duration, 2001)
    q = time_path(w, t, v, a)
    np.testing.assert_allclose(q[[0, -1]], w[[0, -1]], atol=1e-12)
    ends = np.r_[0.0, np.cumsum(need)] / need.sum() * duration
    for k, end in enumerate(ends):  # every waypoint is reached, at rest
        i = int(np.argmin(np.abs(t - end)))
        np.testing.assert_allclose(q[i], w[k], atol=1e-4)
    h = t[1] - t[0]
    vel = np.diff(q, axis=0) / h
    acc = np.diff(vel, axis=0) / h
    assert (np.abs(vel).max(axis=0) <= v * 0.8 + 1e-6).all()
    assert (np.abs(acc).max(axis=0) <= a * 0.8**2 * 1.01).all()


def test_too_little_time_is_a_ratio_above_one():
    w = np.array([[0.0], [3.0]])
    v, a = np.array([2.0]), np.array([5.0])
    assert limit_ratio(w, 1.0, v, a) > 1.0
    assert limit_ratio(w, float(segment_times(w, v, a).sum()), v, a) == pytest.approx(1.0, rel=0.02)


def test_a_path_that_stays_put_stays_put():
    w = np.array([[0.5, 0.5], [0.5, 0.5]])
    np.testing.assert_array_equal(time_path(w, np.linspace(0, 1, 5), np.ones(2), np.ones(2)), np.full((5, 2), 0.5))
