"""The base of the GMM backends (lfd/learning/mixture.py), through both backends (gmm=numpy, gmm=sklearn):
the fitted attributes of the contract, BIC choice of K, parameter and data checks."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import lfd
from lfd.errors import DataError, NotFittedError, ParameterError
from lfd.maths.gaussian import bic, log_likelihood
from lfd.types import MixtureModel

BACKENDS = ["numpy", "sklearn", "riemannian"]
EUCLIDEAN = ["numpy", "sklearn"]  # fit any number of dimensions (gmm=riemannian: [t, pose] only)
CLASS = {"numpy": "NumpyGMM", "sklearn": "SklearnGMM", "riemannian": "RiemannianGMM"}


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
    if name in EUCLIDEAN:  # gmm=riemannian: the density of the tangent-space Gaussians
        assert gmm.log_likelihood_ == pytest.approx(log_likelihood(gmm.model_, X))
    assert gmm.score(X) == pytest.approx(gmm.log_likelihood_)


@pytest.mark.parametrize("name", BACKENDS)
def test_unfitted_use_raises_not_fitted(name, data):
    gmm = lfd.create("gmm", name)
    with pytest.raises(NotFittedError, match=f"This {CLASS[name]} is not fitted yet.*Call fit"):
        gmm.score_samples(data.two_demos(seed=0))
    if name == "numpy":
        with pytest.raises(NotFittedError, match="This NumpyGMM is not fitted yet"):
            _ = gmm.log_likelihood_history_


@pytest.mark.parametrize("name", BACKENDS)
def test_scoring_data_of_another_width_says_so(name, data):
    gmm = lfd.create("gmm", name, n_components=2).fit(data.two_demos(seed=0))
    with pytest.raises(
        DataError,
        match=rf"{CLASS[name]} was fitted on 8 dimensions: expected X with 8 columns, "
        r"received 7\. Pass samples",
    ):
        gmm.score_samples(np.zeros((3, 7)))


@pytest.mark.parametrize("name", EUCLIDEAN)
def test_bic_chooses_the_true_number_of_components(name, data):
    X, _, _ = data.clean_mixture(seed=8)
    gmm = lfd.create("gmm", name, n_components="bic", n_components_range=[1, 5]).fit(X)
    assert sorted(gmm.bic_) == [1, 2, 3, 4, 5]
    assert gmm.n_components_ == 3 == gmm.model_.n_components
    assert gmm.bic_[3] == min(gmm.bic_.values())
    # the recorded value is the documented formula applied to the chosen fit
    assert gmm.bic_[3] == pytest.approx(bic(gmm.log_likelihood_, X.shape[0], 3, 3))


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize(
    "params, message",
    [
        (
            {"n_components": 0},
            r"The 'n_components' parameter of {cls} must be an int in \[1, inf\), the str 'bic' or the str 'auto'\. "
            r"Got 0 instead\.",
        ),
        ({"n_components": "aic"}, r"The 'n_components' parameter of {cls} must be .* Got 'aic' instead\."),
        (
            {"reg_covar": -1.0},
            r"The 'reg_covar' parameter of {cls} must be a float in \[0, inf\)\. Got -1\.0 instead\.",
        ),
        ({"max_iter": 0}, r"The 'max_iter' parameter of {cls} must be an int in \[1, inf\)\. Got 0 instead\."),
        ({"tol": -1e-3}, r"The 'tol' parameter of {cls} must be a float in \[0, inf\)\. Got -0\.001 instead\."),
        ({"random_state": "x"}, r"The 'random_state' parameter of {cls} must be an int in \[0, inf\) or None\."),
        ({"init": "magic"}, r"The 'init' parameter of {cls} must be one of .*'time'.* Got 'magic' instead\."),
        (
            {"n_components_range": [5, 2]},
            r"The 'n_components_range' parameter of {cls} must be a list \[min, max\] "
            r"of two ints with 1 <= min <= max\. Got \[5, 2\] instead\.",
        ),
        ({"n_components_range": [2]}, r"'n_components_range' parameter of {cls} must be .* Got \[2\] instead\."),
    ],
)
def test_parameter_errors(name, params, message):
    if "init" in params and name == "riemannian":
        pytest.skip("gmm=riemannian has no init parameter (it starts from motion slices)")
    with pytest.raises(ParameterError, match=message.format(cls=CLASS[name])):
        lfd.create("gmm", name, **params)
    # the same check runs at fit time, for objects built directly
    gmm = type(lfd.create("gmm", name))(**params)
    with pytest.raises(ParameterError, match=message.format(cls=CLASS[name])):
        gmm.fit(np.zeros((20, 2)))


@pytest.mark.parametrize("name", BACKENDS)
def test_data_errors(name, data):
    gmm = lfd.create("gmm", name, n_components=3)
    with pytest.raises(DataError, match=rf"{CLASS[name]}\.fit expects X as a 2-D array .* shape \(30,\)\. Stack"):
        gmm.fit(np.zeros(30))
    X = data.two_demos(seed=0)
    X[17, 5] = np.nan
    with pytest.raises(DataError, match=r"expects finite numbers in X, received nan at row 17, column 5\. Drop"):
        gmm.fit(X)
    with pytest.raises(
        DataError,
        match=r"at least as many samples as components: expected n_samples >= 3, "
        r"received 2\. Lower n_components",
    ):
        gmm.fit(np.eye(2))
    with pytest.raises(DataError, match=r"expected n_samples >= 10, received 8"):  # the top of the range
        lfd.create("gmm", name, n_components="bic", n_components_range=(2, 10)).fit(
            np.random.default_rng(0).standard_normal((8, 2))
        )


# --------------------------------------------------------------------------- numerical breakdowns, progress
@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda X: X * 1e200, r"\.fit received .*e\+20\d at row \d+, column \d+: expected values within \+-1e\+100"),
        (lambda X: X + 1j, r"\.fit expects real numbers in X, received dtype complex128: a float conversion would"),
    ],
)
def test_absurd_or_complex_data_is_a_data_error(name, make, match, data):
    with pytest.raises(DataError, match=CLASS[name] + match):
        lfd.create("gmm", name, n_components=2).fit(make(data.two_demos(seed=0)))


@pytest.mark.parametrize("name", BACKENDS)
def test_a_numerical_breakdown_is_a_data_error_not_a_linalg_error(name, data, monkeypatch):
    gmm = lfd.create("gmm", name, n_components=2)

    def singular(X, k):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")

    monkeypatch.setattr(gmm, "_fit_k", singular)
    with pytest.raises(
        DataError,
        match=CLASS[name] + r" could not fit 2 components to X of shape \(\d+, 8\): LinAlgError: Eigenvalues did not "
        r"converge\. Expected data on which EM stays finite .* Raise reg_covar \(gmm\.reg_covar=1e-4\), lower "
        r"n_components, or check the data's units and outliers\.",
    ):
        gmm.fit(data.two_demos(seed=0))


@pytest.mark.parametrize("name", BACKENDS)
def test_em_that_produces_nan_is_a_data_error(name, data, monkeypatch):
    gmm = lfd.create("gmm", name, n_components=2)
    real = gmm._fit_k

    def nan_means(X, k):
        fit = real(X, k)
        fit.model = MixtureModel(fit.model.priors, fit.model.means * np.nan, fit.model.covariances)
        return fit

    monkeypatch.setattr(gmm, "_fit_k", nan_means)
    with pytest.raises(DataError, match=r"FloatingPointError: EM produced non-finite parameters"):
        gmm.fit(data.two_demos(seed=0))


@pytest.mark.parametrize("name", BACKENDS)
def test_fit_reports_progress_up_to_the_total(name, data):
    calls: list[tuple[int, int]] = []
    lfd.create("gmm", name, n_components="bic", n_components_range=[2, 3], max_iter=50).fit(
        data.two_demos(seed=0), progress=lambda *c: calls.append(c)
    )
    assert {t for _, t in calls} == {100} and calls[-1] == (100, 100) and (50, 100) in calls
    assert all(b[0] >= a[0] for a, b in itertools.pairwise(calls))
