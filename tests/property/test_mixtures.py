"""GMM and GMR properties.

- GMR with one component is the conditional Gaussian: for ``N(mu, Sigma)`` split into inputs
  ``i`` and outputs ``o``, ``mean(t) = mu_o + S_oi S_ii^-1 (t - mu_i)`` and
  ``cov = S_oo - S_oi S_ii^-1 S_io`` (the same at every query point);
- GMR with K identical components is that same conditional Gaussian;
- EM (``gmm=numpy``) never lowers the likelihood: its per-iteration history
  (``log_likelihood_history_``) does not decrease, whatever the data, ``K``, the
  initialisation and ``reg_covar``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lfd
from lfd.maths.gmr import gmr
from lfd.types import MixtureModel
from tests.property import PROPERTY, spd


def _split(rng: np.random.Generator, d: int) -> tuple[list[int], list[int]]:
    """A random non-empty proper subset of the ``d`` dimensions as inputs, the rest as outputs."""
    order = rng.permutation(d)
    n_in = int(rng.integers(1, d))
    return sorted(order[:n_in].tolist()), sorted(order[n_in:].tolist())


def _conditional(mu: np.ndarray, cov: np.ndarray, ins: list[int], outs: list[int], q: np.ndarray):
    s_ii, s_oi, s_oo = cov[np.ix_(ins, ins)], cov[np.ix_(outs, ins)], cov[np.ix_(outs, outs)]
    gain = np.linalg.solve(s_ii, s_oi.T).T
    return mu[outs] + (q - mu[ins]) @ gain.T, s_oo - gain @ s_oi.T


@settings(PROPERTY, max_examples=100)
@given(
    seed=st.integers(0, 2**32 - 1), d=st.integers(2, 6), m=st.integers(1, 30), scale=st.sampled_from([1e-3, 1.0, 1e3])
)
def test_gmr_with_one_component_is_the_conditional_gaussian(seed: int, d: int, m: int, scale: float):
    rng = np.random.default_rng(seed)
    mu = rng.uniform(-10.0, 10.0, d) * scale
    cov = spd(rng, d, scale)
    ins, outs = _split(rng, d)
    q = mu[ins] + rng.normal(size=(m, len(ins))) * 3.0 * scale
    mean, c = gmr(MixtureModel(np.ones(1), mu[None], cov[None]), q, in_dims=ins, out_dims=outs)
    want_mean, want_cov = _conditional(mu, cov, ins, outs, q)
    assert mean.shape == (m, len(outs)) and c.shape == (m, len(outs), len(outs))
    np.testing.assert_allclose(mean, want_mean, rtol=1e-9, atol=1e-9 * scale)
    np.testing.assert_allclose(c, np.broadcast_to(want_cov, c.shape), rtol=1e-9, atol=1e-9 * scale**2)


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(2, 5), k=st.integers(2, 6))
def test_gmr_with_identical_components_is_the_conditional_gaussian(seed: int, d: int, k: int):
    rng = np.random.default_rng(seed)
    mu, cov = rng.uniform(-5.0, 5.0, d), spd(rng, d)
    ins, outs = _split(rng, d)
    q = mu[ins] + rng.normal(size=(12, len(ins))) * 3.0
    priors = rng.dirichlet(np.ones(k))
    mean, c = gmr(MixtureModel(priors, np.tile(mu, (k, 1)), np.tile(cov, (k, 1, 1))), q, in_dims=ins, out_dims=outs)
    want_mean, want_cov = _conditional(mu, cov, ins, outs, q)
    np.testing.assert_allclose(mean, want_mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(c, np.broadcast_to(want_cov, c.shape), rtol=1e-9, atol=1e-9)


@st.composite
def em_problems(draw) -> tuple[np.ndarray, dict]:
    """Data (n, D) from a few clusters (some duplicated rows and constant columns) and NumpyGMM parameters."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    d = draw(st.integers(1, 4))
    n = draw(st.integers(8, 120))
    centres = rng.uniform(-10.0, 10.0, (draw(st.integers(1, 4)), d))
    X = centres[rng.integers(0, len(centres), n)] + rng.normal(size=(n, d)) * draw(st.sampled_from([1e-3, 0.1, 2.0]))
    if draw(st.booleans()):  # repeated samples, as aligned demonstrations have
        X[: n // 3] = X[n // 3 : 2 * (n // 3)]
    if d > 1 and draw(st.booleans()):  # a dimension that never moves (a demonstration that never rotates)
        X[:, -1] = 0.5
    params = {
        "n_components": draw(st.integers(1, min(5, n))),
        "init": draw(st.sampled_from(["motion", "time", "random"])),
        "reg_covar": draw(st.sampled_from([1e-8, 1e-6, 1e-3])),
        "max_iter": 40,
        "tol": 0.0,  # never stop early: every iteration is checked
        "random_state": seed % 1000,
    }
    return X, params


@pytest.mark.slow
@settings(PROPERTY, max_examples=150)
@given(problem=em_problems())
def test_em_never_lowers_the_likelihood(problem: tuple[np.ndarray, dict]):
    X, params = problem
    gmm = lfd.create("gmm", "numpy", **params).fit(X)
    history = np.array(gmm._history)
    assert len(history) == gmm.n_iter_ >= 1 and np.isfinite(history).all()
    assert history.tolist() == gmm.log_likelihood_history_
    drops = np.diff(history)
    # rounding only: the log-density under a covariance of condition number kappa is exact to about
    # eps * kappa (a component collapsed onto the reg_covar floor has kappa up to 1e10 here)
    eig = np.linalg.eigvalsh(gmm.model_.covariances)
    kappa = float((eig[:, -1] / eig[:, 0]).max())
    tolerance = 100.0 * np.finfo(float).eps * kappa * (1.0 + np.abs(history[1:]))
    assert (drops >= -tolerance).all(), f"EM lowered the likelihood at iterations {np.flatnonzero(drops < -tolerance)}"
    assert gmm.log_likelihood_ == np.float64(gmm.score(X))
