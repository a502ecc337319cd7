"""Outputs are finite, with unit quaternions.

- :func:`lfd.maths.gmr.learned_trajectory` on random valid mixtures over
  ``[t, x, y, z, qx, qy, qz, qw]`` (the quaternion means in one hemisphere, as lfd prepares
  the demonstrations): finite poses with unit quaternions, finite symmetric positive
  semi-definite covariances whose quaternion block has no variance along the quaternion;
- :mod:`lfd.quaternion`: unit outputs from unit (or any non-zero) inputs, rotations that keep
  lengths, angles in [0, 180], sign continuity.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd import quaternion as quat
from lfd.maths.gmr import learned_trajectory
from lfd.types import MixtureModel
from tests.property import PROPERTY, spd, unit_quaternion

SEEDS = st.integers(0, 2**32 - 1)


def _mixture(rng: np.random.Generator, k: int, duration: float, spread: float) -> MixtureModel:
    """K components along time; quaternion means within 60 degrees of one reference (one hemisphere)."""
    ref = unit_quaternion(rng)
    means = np.empty((k, 8))
    means[:, 0] = np.sort(rng.uniform(0.0, duration, k))
    means[:, 1:4] = rng.uniform(-1.0, 1.0, (k, 3))
    for i in range(k):
        q = quat.normalize(ref + rng.normal(size=4) * 0.3)
        means[i, 4:] = q if np.dot(q, ref) > 0.5 else ref
    covs = np.empty((k, 8, 8))
    for i in range(k):
        scales = np.array([duration / k, *([spread] * 7)])
        c = spd(rng, 8, 1.0, floor=0.1) * np.outer(scales, scales) * 0.1
        covs[i] = 0.5 * (c + c.T)
    return MixtureModel(rng.dirichlet(np.ones(k)), means, covs)


@settings(PROPERTY, max_examples=100)
@given(
    seed=SEEDS,
    k=st.integers(1, 8),
    duration=st.sampled_from([0.5, 5.0, 60.0]),
    spread=st.sampled_from([1e-3, 0.01, 0.05]),
    m=st.integers(1, 60),
)
def test_learned_trajectories_are_finite_with_unit_quaternions(seed, k, duration, spread, m):
    rng = np.random.default_rng(seed)
    model = _mixture(rng, k, duration, spread)
    t = np.sort(rng.uniform(-0.2 * duration, 1.2 * duration, m))  # also a little outside the demonstration
    traj = learned_trajectory(model, t)
    assert traj.pose.shape == (m, 7) and traj.covariance.shape == (m, 7, 7)
    assert np.isfinite(traj.pose).all() and np.isfinite(traj.covariance).all()
    np.testing.assert_allclose(np.linalg.norm(traj.pose[:, 3:], axis=1), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(traj.covariance, np.swapaxes(traj.covariance, -1, -2))
    scale = np.abs(traj.covariance).max(axis=(1, 2))
    assert (np.linalg.eigvalsh(traj.covariance).min(axis=1) >= -1e-9 * (1.0 + scale)).all()
    # the quaternion block lies in the tangent space of the unit sphere: no variance along q
    along = np.einsum("mi,mij,mj->m", traj.pose[:, 3:], traj.covariance[:, 3:, 3:], traj.pose[:, 3:])
    assert (np.abs(along) <= 1e-9 * (1.0 + scale)).all()


@PROPERTY
@given(seed=SEEDS, n=st.integers(1, 50), log_scale=st.floats(-100.0, 100.0))
def test_normalize_gives_unit_quaternions(seed, n, log_scale):
    q = np.random.default_rng(seed).normal(size=(n, 4)) * 10.0**log_scale
    u = quat.normalize(q)
    assert np.isfinite(u).all()
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat.normalize(u), u, atol=1e-15)


@PROPERTY
@given(seed=SEEDS, n=st.integers(1, 50))
def test_products_rotations_and_conversions_keep_unit_norm(seed, n):
    rng = np.random.default_rng(seed)
    a, b = unit_quaternion(rng, n), unit_quaternion(rng, n)
    ab = quat.multiply(a, b)
    np.testing.assert_allclose(np.linalg.norm(ab, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat.multiply(a, quat.conjugate(a)), np.tile([0, 0, 0, 1.0], (n, 1)), atol=1e-12)
    v = rng.normal(size=(n, 3)) * 10.0
    np.testing.assert_allclose(np.linalg.norm(quat.rotate(a, v), axis=1), np.linalg.norm(v, axis=1), rtol=1e-12)
    np.testing.assert_allclose(quat.rotate(ab, v), quat.rotate(a, quat.rotate(b, v)), atol=1e-10)
    axis, angle = rng.normal(size=3), rng.uniform(-10.0, 10.0, n)
    np.testing.assert_allclose(np.linalg.norm(quat.from_axis_angle(axis, angle), axis=1), 1.0, atol=1e-12)
    for q in a[:5]:  # from_matrix(R(q)) is q up to sign, with w >= 0
        R = np.column_stack([quat.rotate(q, e) for e in np.eye(3)])
        back = quat.from_matrix(R)
        assert np.isfinite(back).all() and back[3] >= 0
        assert abs(np.linalg.norm(back) - 1.0) < 1e-12 and abs(abs(np.dot(back, q)) - 1.0) < 1e-9
    np.testing.assert_array_equal(quat.wxyz_to_xyzw(np.roll(a, 1, axis=1)), a)


@PROPERTY
@given(seed=SEEDS, n=st.integers(1, 50))
def test_angles_are_in_range_and_sign_blind(seed, n):
    rng = np.random.default_rng(seed)
    a, b = unit_quaternion(rng, n), unit_quaternion(rng, n)
    angle = quat.angle_deg(a, b)
    assert np.isfinite(angle).all() and (angle >= 0).all() and (angle <= 180).all()
    np.testing.assert_allclose(quat.angle_deg(a, -b), angle, atol=1e-6)
    np.testing.assert_allclose(quat.angle_deg(a, a), 0.0, atol=1e-5)


@PROPERTY
@given(seed=SEEDS, n=st.integers(1, 60))
def test_sign_continuity_keeps_rotations_and_removes_jumps(seed, n):
    rng = np.random.default_rng(seed)
    q = unit_quaternion(rng, n) * rng.choice([-1.0, 1.0], size=(n, 1))
    c = quat.make_continuous(q)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", c, q)), 1.0, atol=1e-12)  # same rotations
    assert (np.einsum("ij,ij->i", c[1:], c[:-1]) >= 0).all()
    h = quat.to_hemisphere(c, q[0])
    assert float(np.dot(h.mean(axis=0), q[0])) >= 0 and np.isfinite(h).all()
