"""Both GMM backends (gmm=sklearn, gmm=numpy): EM properties, initialisations, agreement, real data.

What the backends share through their base (the fitted attributes, BIC, parameter and data checks)
is tested in tests/learning/test_mixture.py.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import lfd
from lfd.errors import DataError, ParameterError
from tests.conftest import shared_data

BACKENDS = ["numpy", "sklearn"]


def test_numpy_em_never_decreases_the_log_likelihood(data):
    # degenerate pose data (constant quaternion) and many components: where a naive
    # "+ reg_covar * I" update makes the log-likelihood dip
    X = data.two_demos(seed=2)
    for k in (3, 8, 12):
        gmm = lfd.create("gmm", "numpy", n_components=k, reg_covar=1e-4, tol=1e-10, max_iter=300).fit(X)
        hist = np.array(gmm.log_likelihood_history_)
        assert len(hist) == gmm.n_iter_ > 5
        steps = np.diff(hist)
        assert (steps >= -1e-9 * np.abs(hist[1:])).all(), f"K={k}: log-likelihood decreased by {steps.min()}"
        assert hist[-1] == pytest.approx(gmm.log_likelihood_)


@pytest.mark.parametrize("name", BACKENDS)
def test_covariances_stay_positive_definite_on_constant_dimensions(name, data):
    X = data.two_demos(seed=3)
    assert np.ptp(X[:, 4:], axis=0).max() == 0.0  # the quaternion columns are constant
    gmm = lfd.create("gmm", name, n_components=6).fit(X)
    for cov in gmm.model_.covariances:
        np.linalg.cholesky(cov)  # raises LinAlgError if not positive definite
        assert np.linalg.eigvalsh(cov).min() >= 0.99e-6
    assert np.isfinite(gmm.log_likelihood_)


def test_numpy_without_regularisation_on_constant_dimensions_says_how_to_fix(data):
    gmm = lfd.create("gmm", "numpy", n_components=3, reg_covar=0.0)
    with pytest.raises(DataError, match=r"not positive definite.*Raise reg_covar"):
        gmm.fit(data.two_demos(seed=3))


@pytest.mark.parametrize("init", ["time", "motion"])
def test_sliced_initialisations_are_deterministic_and_follow_time(data, init):
    X = data.two_demos(seed=4)
    a = lfd.create("gmm", "numpy", n_components=5, init=init, random_state=1).fit(X)
    b = lfd.create("gmm", "numpy", n_components=5, init=init, random_state=2).fit(X)
    np.testing.assert_array_equal(a.model_.means, b.model_.means)
    # components stay ordered along the trajectory, one per time segment
    assert (np.diff(a.model_.means[:, 0]) > 0).all()


def test_numpy_random_initialisation_uses_the_seed(data):
    X, _, _ = data.clean_mixture(seed=5)
    a = lfd.create("gmm", "numpy", n_components=3, init="random", random_state=1, max_iter=1).fit(X)
    b = lfd.create("gmm", "numpy", n_components=3, init="random", random_state=1, max_iter=1).fit(X)
    c = lfd.create("gmm", "numpy", n_components=3, init="random", random_state=2, max_iter=1).fit(X)
    np.testing.assert_array_equal(a.model_.means, b.model_.means)
    assert not np.allclose(a.model_.means, c.model_.means)


@pytest.mark.parametrize("name", BACKENDS)
def test_recovers_a_clean_mixture(name, data):
    X, means, covs = data.clean_mixture(seed=6)
    gmm = lfd.create("gmm", name, n_components=3).fit(X)
    order = [int(np.argmin(np.linalg.norm(gmm.model_.means - mu, axis=1))) for mu in means]
    assert sorted(order) == [0, 1, 2]
    np.testing.assert_allclose(gmm.model_.means[order], means, atol=0.01)
    np.testing.assert_allclose(gmm.model_.covariances[order], covs, atol=0.01)
    np.testing.assert_allclose(gmm.model_.priors, 1 / 3, atol=0.005)


def test_both_backends_reach_the_same_log_likelihood(data):
    X, _, _ = data.clean_mixture(seed=7)
    a = lfd.create("gmm", "numpy", n_components=3).fit(X)
    b = lfd.create("gmm", "sklearn", n_components=3).fit(X)
    assert a.log_likelihood_ == pytest.approx(b.log_likelihood_, abs=1e-3)
    # and on trajectory data with the same (time-sliced) initialisation
    T = data.two_demos(seed=7)
    a = lfd.create("gmm", "numpy", n_components=5).fit(T)
    b = lfd.create("gmm", "sklearn", n_components=5, init="time").fit(T)
    assert a.log_likelihood_ == pytest.approx(b.log_likelihood_, abs=0.05)


def test_sklearn_n_init_must_be_positive():
    with pytest.raises(ParameterError, match=r"The 'n_init' parameter of SklearnGMM must be an int in \[1, inf\)"):
        lfd.create("gmm", "sklearn", n_init=0)


@pytest.mark.parametrize("name", BACKENDS)
def test_real_demonstrations_fit(name, data):
    # two real kinesthetic demonstrations (RoboTasks9 "pouring", Franka Panda), as the pipeline stacks them
    X = data.real_pose_demos(shared_data("robottasks9", "pouring.npy"))
    gmm = lfd.create("gmm", name, n_components=6).fit(X)
    assert gmm.converged_
    for cov in gmm.model_.covariances:
        np.linalg.cholesky(cov)
    # the mixture explains the data far better than one Gaussian
    one = lfd.create("gmm", name, n_components=1).fit(X)
    assert gmm.log_likelihood_ > one.log_likelihood_ + 1.0


def test_registration_does_not_import_sklearn():
    code = (
        "import sys, lfd_sklearn, lfd_numpy_gmm\n"
        "from lfd.plugins import Registry\n"
        "r = Registry(); lfd_sklearn.lfd_register(r); lfd_numpy_gmm.lfd_register(r)\n"
        "assert r.names('gmm') == ['numpy', 'sklearn'], r.names('gmm')\n"
        "assert 'sklearn' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
