"""GMR (paper eq. 4): analytical conditionals, vectorisation, stability, the pose trajectory."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import DataError
from lfd.maths.gmr import gmr, learned_trajectory
from lfd.types import LearnedTrajectory, MixtureModel
from tests.conftest import shared_data


def random_model(seed: int, k: int, d: int) -> MixtureModel:
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((k, d, d))
    covs = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(d)
    return MixtureModel(rng.dirichlet(np.ones(k)), rng.standard_normal((k, d)) * 2.0, covs)


def loop_reference(model: MixtureModel, points: np.ndarray, ins: list[int], outs: list[int]):
    """GMR one query point at a time, with plain densities and the textbook formulas."""
    means, covs = [], []
    for p in points:
        dens, cm, cc = [], [], []
        for pi, mu, s in zip(model.priors, model.means, model.covariances):
            s_ii, s_oi, s_oo = s[np.ix_(ins, ins)], s[np.ix_(outs, ins)], s[np.ix_(outs, outs)]
            r = p - mu[ins]
            dens.append(pi * np.exp(-0.5 * r @ np.linalg.solve(s_ii, r)) / np.sqrt(np.linalg.det(2 * np.pi * s_ii)))
            cm.append(mu[outs] + s_oi @ np.linalg.solve(s_ii, r))
            cc.append(s_oo - s_oi @ np.linalg.solve(s_ii, s_oi.T))
        alpha = np.array(dens) / np.sum(dens)
        m = sum(a * c for a, c in zip(alpha, cm))
        # the law of total covariance, in the form sum_k alpha_k (C_k + m_k m_k^T) - m m^T
        c = sum(a * (ck + np.outer(mk, mk)) for a, ck, mk in zip(alpha, cc, cm)) - np.outer(m, m)
        means.append(m)
        covs.append(c)
    return np.array(means), np.array(covs)


def test_single_gaussian_is_the_analytical_conditional():
    model = random_model(seed=0, k=1, d=4)
    mu, s = model.means[0], model.covariances[0]
    t = np.linspace(-3, 3, 7)
    mean, cov = gmr(model, t)
    gain = s[1:, :1] / s[0, 0]
    np.testing.assert_allclose(mean, mu[1:] + (t[:, None] - mu[0]) * gain.T, rtol=1e-12)
    np.testing.assert_allclose(cov, np.broadcast_to(s[1:, 1:] - gain @ s[:1, 1:], (7, 3, 3)), rtol=1e-12, atol=1e-12)


def test_vectorised_result_equals_a_per_point_loop():
    model = random_model(seed=1, k=4, d=5)
    t = np.random.default_rng(1).uniform(-4, 4, 50)
    mean, cov = gmr(model, t)
    ref_mean, ref_cov = loop_reference(model, t[:, None], [0], [1, 2, 3, 4])
    np.testing.assert_allclose(mean, ref_mean, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(cov, ref_cov, rtol=1e-8, atol=1e-9)


def test_several_inputs_and_chosen_outputs():
    model = random_model(seed=2, k=3, d=5)
    pts = np.random.default_rng(2).standard_normal((20, 2))
    mean, cov = gmr(model, pts, in_dims=(0, 3), out_dims=(4, 1))
    assert mean.shape == (20, 2) and cov.shape == (20, 2, 2)
    ref_mean, ref_cov = loop_reference(model, pts, [0, 3], [4, 1])
    np.testing.assert_allclose(mean, ref_mean, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(cov, ref_cov, rtol=1e-8, atol=1e-9)


def test_stable_far_from_every_component():
    # two components; at t = 1e4 every density underflows to 0 in linear space
    model = MixtureModel(
        np.array([0.5, 0.5]),
        np.array([[0.0, 0.0], [1.0, 5.0]]),
        np.array([[[1.0, 0.5], [0.5, 1.0]], [[4.0, 0.0], [0.0, 1.0]]]),
    )
    mean, cov = gmr(model, np.array([1e4, -1e4]))
    assert np.isfinite(mean).all() and np.isfinite(cov).all()
    # the wider component's tail dominates both far ends: its conditional (no correlation) is 5 +- 1
    np.testing.assert_allclose(mean[:, 0], 5.0)
    np.testing.assert_allclose(cov[:, 0, 0], 1.0)


def test_covariance_includes_the_spread_of_the_means():
    # two equal components, same t, different outputs: at the mid point the outputs disagree by 2
    model = MixtureModel(
        np.array([0.5, 0.5]), np.array([[0.0, -1.0], [0.0, 1.0]]), np.tile(np.diag([1.0, 0.01]), (2, 1, 1))
    )
    mean, cov = gmr(model, np.array([0.0]))
    assert mean[0, 0] == pytest.approx(0.0)
    assert cov[0, 0, 0] == pytest.approx(0.01 + 1.0)  # within-component 0.01 + spread of means 1


@pytest.mark.parametrize("name", ["numpy", "sklearn"])
def test_reproduces_a_smooth_curve_fitted_by_the_gmm(name):
    rng = np.random.default_rng(3)
    t = np.tile(np.linspace(0, 2 * np.pi, 400), 2)
    X = np.column_stack([t, np.sin(t) + 0.02 * rng.standard_normal(t.size)])
    gmm = lfd.create("gmm", name, n_components=8).fit(X)
    grid = np.linspace(0, 2 * np.pi, 200)
    mean, cov = gmr(gmm.model_, grid)
    assert np.sqrt(np.mean((mean[:, 0] - np.sin(grid)) ** 2)) < 0.03
    # the predicted spread is of the order of the noise (0.02 std), not of the curve
    assert 0.01 < np.sqrt(np.median(cov[:, 0, 0])) < 0.06


def test_learned_trajectory_from_real_demonstrations(data):
    X = data.real_pose_demos(shared_data("robottasks9", "pouring.npy"))
    model = lfd.create("gmm", "numpy", n_components=10).fit(X).model_
    t = X[:1000, 0]
    traj = learned_trajectory(model, t)
    assert isinstance(traj, LearnedTrajectory)
    assert traj.pose.shape == (1000, 7) and traj.covariance.shape == (1000, 7, 7)
    np.testing.assert_allclose(np.linalg.norm(traj.pose[:, 3:], axis=1), 1.0, rtol=1e-12)
    # the learned path runs between the two demonstrations: close to their mean, in metres
    demo_mean = 0.5 * (X[:1000, 1:4] + X[1000:, 1:4])
    assert np.sqrt(np.mean(np.sum((traj.pose[:, :3] - demo_mean) ** 2, axis=1))) < 0.01  # the demos are 0.063 m apart
    # the covariance is symmetric positive semi-definite, with no variance along the unit quaternion
    np.testing.assert_allclose(traj.covariance, np.swapaxes(traj.covariance, 1, 2))
    assert np.linalg.eigvalsh(traj.covariance).min() > -1e-12
    along = np.einsum("mi,mij,mj->m", traj.pose[:, 3:], traj.covariance[:, 3:, 3:], traj.pose[:, 3:])
    assert np.abs(along).max() < 1e-12


def test_quaternion_covariance_is_propagated_through_the_normalisation():
    model = random_model(seed=4, k=2, d=8)
    t = np.array([0.3])
    mean, cov = gmr(model, t)
    traj = learned_trajectory(model, t)
    q = mean[0, 3:]

    def unit(v):
        return v / np.linalg.norm(v)

    eps = 1e-6
    jac = np.column_stack([(unit(q + eps * e) - unit(q - eps * e)) / (2 * eps) for e in np.eye(4)])
    np.testing.assert_allclose(traj.covariance[0, 3:, 3:], jac @ cov[0, 3:, 3:] @ jac.T, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(traj.covariance[0, :3, 3:], cov[0, :3, 3:] @ jac.T, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(traj.covariance[0, :3, :3], cov[0, :3, :3])
    np.testing.assert_allclose(traj.pose[0], np.concatenate([mean[0, :3], unit(q)]))


def test_gmr_errors():
    model = random_model(seed=5, k=2, d=3)
    with pytest.raises(
        DataError,
        match=r"in_dims must be distinct dimension indices .* values in \[0, 2\], "
        r"received \[3\]",
    ):
        gmr(model, np.zeros(4), in_dims=(3,))
    with pytest.raises(DataError, match=r"in_dims \[0\] and out_dims \[0, 1\] overlap: expected disjoint"):
        gmr(model, np.zeros(4), out_dims=(0, 1))
    with pytest.raises(DataError, match=r"finite array of shape \(m,\) or \(m, 2\) .* received shape \(4,\)\. Pass"):
        gmr(model, np.zeros(4), in_dims=(0, 1))
    with pytest.raises(DataError, match=r"received shape \(2,\) with NaN or inf"):
        gmr(model, np.array([0.0, np.nan]))


def test_learned_trajectory_errors():
    with pytest.raises(DataError, match=r"expected D = 8, received D = 3\. Fit the GMM on np\.column_stack"):
        learned_trajectory(random_model(seed=6, k=2, d=3), np.zeros(5))
    with pytest.raises(DataError, match=r"query times as a 1-D array \(m,\), received shape \(5, 1\)"):
        learned_trajectory(random_model(seed=6, k=2, d=8), np.zeros((5, 1)))
    # demonstrations that mix q and -q: the regressed quaternion averages to zero
    means = np.zeros((2, 8))
    means[:, 7] = [1.0, -1.0]
    model = MixtureModel(np.array([0.5, 0.5]), means, np.tile(np.eye(8) * 1e-2, (2, 1, 1)))
    with pytest.raises(DataError, match=r"quaternion at t = 0 s has norm 0: .* mix q and -q\. Make the quaternions"):
        learned_trajectory(model, np.array([0.0]))
