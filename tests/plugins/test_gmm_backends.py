"""Both GMM backends (gmm=sklearn, gmm=numpy): contract, EM properties, BIC, errors, real data."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import lfd
from lfd.errors import DataError, NotFittedError, ParameterError
from lfd.gmm_common import bic, log_likelihood, n_parameters
from lfd.types import MixtureModel
from tests.conftest import shared_data

BACKENDS = ["numpy", "sklearn"]
CLASS = {"numpy": "NumpyGMM", "sklearn": "SklearnGMM"}


@pytest.mark.parametrize("name", BACKENDS)
def test_fit_sets_the_contract_attributes(name, data):
    X = data.two_demos(seed=1)
    gmm = lfd.create("gmm", name, n_components=4)
    assert gmm.fit(X) is gmm
    assert isinstance(gmm.model_, MixtureModel)
    assert gmm.model_.means.shape == (4, 8) and gmm.model_.covariances.shape == (4, 8, 8)
    assert gmm.n_components_ == 4 and gmm.n_iter_ >= 1 and isinstance(gmm.converged_, bool)
    np.testing.assert_allclose(gmm.model_.priors.sum(), 1.0)
    # log_likelihood_ is the mean per-sample log-density of the training data under model_
    assert gmm.log_likelihood_ == pytest.approx(log_likelihood(gmm.model_, X))
    assert gmm.score(X) == pytest.approx(gmm.log_likelihood_)


@pytest.mark.parametrize("name", BACKENDS)
def test_unfitted_use_raises_not_fitted(name, data):
    gmm = lfd.create("gmm", name)
    with pytest.raises(NotFittedError, match=f"This {CLASS[name]} is not fitted yet.*Call fit"):
        gmm.score_samples(data.two_demos(seed=0))
    if name == "numpy":
        with pytest.raises(NotFittedError, match="This NumpyGMM is not fitted yet"):
            gmm.log_likelihood_history_


@pytest.mark.parametrize("name", BACKENDS)
def test_scoring_data_of_another_width_says_so(name, data):
    gmm = lfd.create("gmm", name, n_components=2).fit(data.two_demos(seed=0))
    with pytest.raises(DataError, match=rf"{CLASS[name]} was fitted on 8 dimensions: expected X with 8 columns, "
                                        r"received 7\. Pass samples"):
        gmm.score_samples(np.zeros((3, 7)))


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
    with pytest.raises(DataError, match="not positive definite.*Raise reg_covar"):
        gmm.fit(data.two_demos(seed=3))


@pytest.mark.parametrize("init", ["time", "motion"])
def test_sliced_initialisations_are_deterministic_and_follow_time(data, init):
    X = data.two_demos(seed=4)
    a = lfd.create("gmm", "numpy", n_components=5, init=init, random_state=1).fit(X)
    b = lfd.create("gmm", "numpy", n_components=5, init=init, random_state=2).fit(X)
    np.testing.assert_array_equal(a.model_.means, b.model_.means)
    # components stay ordered along the trajectory, one per time segment
    assert (np.diff(a.model_.means[:, 0]) > 0).all()


def test_motion_slices_spend_few_components_on_a_wait():
    from lfd.gmm_common import motion_sliced_init, time_sliced_init

    # two aligned demos: 10 s of motion along x, then 10 s holding still
    t = np.linspace(0.0, 20.0, 401)
    x = np.minimum(t, 10.0) / 10.0
    X = np.vstack([np.column_stack([t, x + dx, np.zeros_like(t)]) for dx in (0.0, 0.01)])
    n_waiting = {name: int((init(X, 8, 1e-6).means[:, 0] > 10.0).sum())
                 for name, init in (("time", time_sliced_init), ("motion", motion_sliced_init))}
    assert n_waiting == {"time": 4, "motion": 2}  # half the progress is time: a quarter of it is the wait
    np.testing.assert_array_equal(motion_sliced_init(X[:, :1], 3, 1e-6).means, time_sliced_init(X[:, :1], 3, 1e-6).means)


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


@pytest.mark.parametrize("name", BACKENDS)
def test_bic_chooses_the_true_number_of_components(name, data):
    X, _, _ = data.clean_mixture(seed=8)
    gmm = lfd.create("gmm", name, n_components="bic", n_components_range=[1, 5]).fit(X)
    assert sorted(gmm.bic_) == [1, 2, 3, 4, 5]
    assert gmm.n_components_ == 3 == gmm.model_.n_components
    assert gmm.bic_[3] == min(gmm.bic_.values())
    # the recorded value is the documented formula applied to the chosen fit
    assert gmm.bic_[3] == pytest.approx(bic(gmm.log_likelihood_, X.shape[0], 3, 3))


def test_bic_parameter_count_for_full_covariances():
    # K=1, D=2: 2 means + 3 covariance entries; each extra component adds a prior, 2 means, 3 entries
    assert n_parameters(1, 2) == 5
    assert n_parameters(3, 2) == 2 + 3 * 2 + 3 * 3
    assert n_parameters(4, 8) == 3 + 32 + 4 * 36


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("params, message", [
    ({"n_components": 0}, r"The 'n_components' parameter of {cls} must be an int in \[1, inf\) or the str 'bic'\. "
                          r"Got 0 instead\."),
    ({"n_components": "aic"}, r"The 'n_components' parameter of {cls} must be .* Got 'aic' instead\."),
    ({"reg_covar": -1.0}, r"The 'reg_covar' parameter of {cls} must be a float in \[0, inf\)\. Got -1\.0 instead\."),
    ({"max_iter": 0}, r"The 'max_iter' parameter of {cls} must be an int in \[1, inf\)\. Got 0 instead\."),
    ({"tol": -1e-3}, r"The 'tol' parameter of {cls} must be a float in \[0, inf\)\. Got -0\.001 instead\."),
    ({"random_state": "x"}, r"The 'random_state' parameter of {cls} must be an int in \[0, inf\) or None\."),
    ({"init": "magic"}, r"The 'init' parameter of {cls} must be one of .*'time'.* Got 'magic' instead\."),
    ({"n_components_range": [5, 2]}, r"The 'n_components_range' parameter of {cls} must be a list \[min, max\] "
                                     r"of two ints with 1 <= min <= max\. Got \[5, 2\] instead\."),
    ({"n_components_range": [2]}, r"'n_components_range' parameter of {cls} must be .* Got \[2\] instead\."),
])
def test_parameter_errors(name, params, message):
    with pytest.raises(ParameterError, match=message.format(cls=CLASS[name])):
        lfd.create("gmm", name, **params)
    # the same check runs at fit time, for objects built directly
    gmm = type(lfd.create("gmm", name))(**params)
    with pytest.raises(ParameterError, match=message.format(cls=CLASS[name])):
        gmm.fit(np.zeros((20, 2)))


def test_sklearn_n_init_must_be_positive():
    with pytest.raises(ParameterError, match=r"The 'n_init' parameter of SklearnGMM must be an int in \[1, inf\)"):
        lfd.create("gmm", "sklearn", n_init=0)


@pytest.mark.parametrize("name", BACKENDS)
def test_data_errors(name, data):
    gmm = lfd.create("gmm", name, n_components=3)
    with pytest.raises(DataError, match=rf"{CLASS[name]}\.fit expects X as a 2-D array .* shape \(30,\)\. Stack"):
        gmm.fit(np.zeros(30))
    X = data.two_demos(seed=0)
    X[17, 5] = np.nan
    with pytest.raises(DataError, match=r"expects finite numbers in X, received nan at row 17, column 5\. Drop"):
        gmm.fit(X)
    with pytest.raises(DataError, match=r"at least as many samples as components: expected n_samples >= 3, "
                                        r"received 2\. Lower n_components"):
        gmm.fit(np.eye(2))
    with pytest.raises(DataError, match=r"expected n_samples >= 10, received 8"):  # the top of the range
        lfd.create("gmm", name, n_components="bic", n_components_range=(2, 10)).fit(np.random.default_rng(0).standard_normal((8, 2)))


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
    code = ("import sys, lfd_sklearn, lfd_numpy_gmm\n"
            "from lfd.plugins import Registry\n"
            "r = Registry(); lfd_sklearn.lfd_register(r); lfd_numpy_gmm.lfd_register(r)\n"
            "assert r.names('gmm') == ['numpy', 'sklearn'], r.names('gmm')\n"
            "assert 'sklearn' not in sys.modules\n")
    subprocess.run([sys.executable, "-c", code], check=True)
