"""condition_on_start: the reproduction starts where it is told and bends as the demonstrations did."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.learning.conditioning import align_to_trajectory, condition_on_start, from_tangent, to_tangent
from lfd.types import ArmResult, LearnedTrajectory, MixtureModel, Selection

N = 120
T = np.linspace(0.0, 4.0, N)


def _demo(a: float, b: float, yaw: float) -> np.ndarray:
    """A reach whose start offset ``a`` (x) carries on to mid-motion, ``b`` (y) only at the start; turns by ``yaw``."""
    u = T / T[-1]
    x = 0.3 * u + a * (1.0 - u) * np.cos(np.pi * u / 2) + 0.4 * a * np.sin(np.pi * u)  # a bends the middle too
    y = 0.1 * np.sin(np.pi * u) + b * np.exp(-20 * u)
    z = 0.2 + 0.0 * u
    q = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), (0.5 + yaw) * u + yaw * (1 - u))
    return np.column_stack([x, y, z, q])


def _result(demos: np.ndarray) -> ArmResult:
    """An ArmResult whose trajectory is the demonstrations' mean and which holds them aligned."""
    mean = demos.mean(axis=0)
    mean[:, 3:] = quat.normalize(mean[:, 3:])
    k = len(demos)
    sel = Selection(
        np.zeros((k, k, 7)), np.zeros(k), 0, tuple(range(1, k)), np.column_stack([np.arange(N)] * 2), demos, T
    )
    model = MixtureModel(np.ones(1), np.zeros((1, 8)), np.eye(8)[None])
    return ArmResult("left", tuple(range(k)), sel, model, LearnedTrajectory(T, mean, np.zeros((N, 7, 7))), 0.0)


def _demos(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([_demo(*rng.normal(0.0, [0.05, 0.02, 0.1])) for _ in range(n)])


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a[:, :3] - b[:, :3]) ** 2, axis=1))))


def test_starts_at_the_start_and_bends_as_the_demonstrations_did():
    result = _result(_demos(12))
    held = _demo(0.08, -0.03, 0.15)  # a start outside most of the demonstrations
    got = condition_on_start(result, None, held[0])
    assert got.note is None
    np.testing.assert_allclose(got.pose[0], held[0], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(got.pose[:, 3:], axis=1), 1.0, atol=1e-12)
    mean = result.trajectory.pose
    d0 = to_tangent(mean[:1], held[None, :1])[0, 0]
    shifted = from_tangent(mean, np.repeat(d0[None], N, axis=0))  # a plain shift of the mean
    err, unconditioned, shift = _rmse(got.pose, held), _rmse(mean, held), _rmse(shifted, held)
    assert err < 0.35 * unconditioned and err < 0.5 * shift, (err, unconditioned, shift)
    assert quat.angle_deg(got.pose[:, 3:], held[:, 3:]).max() < 1.0  # the yaw offset is carried along


def test_too_few_demonstrations_fall_back_and_say_so():
    result = _result(_demos(3))
    got = condition_on_start(result, None, _demo(0.08, -0.03, 0.15)[0])
    np.testing.assert_array_equal(got.pose, result.trajectory.pose)
    assert (
        got.note is not None
        and "3 demonstration(s)" in got.note
        and "varies in 3 dimension(s)" in got.note
        and "at least 4" in got.note
    )


def test_demonstrations_passed_in_are_resampled_and_checked():
    demos = _demos(12)
    result = _result(demos[:2])  # the result keeps only a pair: pass all of them
    start = _demo(0.08, -0.03, 0.15)[0]
    got = condition_on_start(result, [d[::2] for d in demos], start)
    assert got.note is None and got.pose.shape == (N, 7)
    with pytest.raises(DataError, match=r"aligned demonstration 1 must be a finite \(n, 7\) array.*received shape"):
        condition_on_start(result, [demos[0], demos[1][:, :3]], start)


def test_a_start_that_is_not_a_pose_is_refused():
    result = _result(_demos(12))
    with pytest.raises(DataError, match=r"the start must be one finite pose of shape \(7,\).*received shape \(3,\)"):
        condition_on_start(result, None, np.zeros(3))


def test_align_to_trajectory_keeps_each_start():
    demos = _demos(4)
    result = _result(demos)
    warped = align_to_trajectory(result, [d[::3] for d in demos], lfd.create("dtw", "numba"))
    assert all(w.shape == (N, 7) for w in warped)
    for w, d in zip(warped, demos):
        np.testing.assert_allclose(w[0], d[0], atol=1e-12)
