"""``gmm=numpy``: expectation-maximisation for a full-covariance Gaussian mixture, in numpy.

Vectorised over samples and components; log-densities through the Cholesky
factor of each covariance; responsibilities normalised in log space. The
initial mixture is sliced along time: ``K`` consecutive segments of the
trajectory, either of equal progress (``init="motion"``, the default: half
elapsed time, half distance travelled, so that waiting stretches get fewer
components; see :func:`lfd.maths.gaussian.motion_sliced_init`) or of equal duration
(``init="time"``, pbdlib's habit); or ``K`` distinct random samples as means
with the data covariance (``init="random"``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from lfd.learning.mixture import DEFAULT_REG_COVAR, FitResult, MixtureEstimator
from lfd.maths.gaussian import floor_eigenvalues, logsumexp, motion_sliced_init, time_sliced_init, weighted_log_prob
from lfd.params import Options
from lfd.stages import check_is_fitted
from lfd.types import MixtureModel


class NumpyGMM(MixtureEstimator):
    """Gaussian mixture fitted with our own EM (paper eq. 3).

    Parameters
    ----------
    n_components : int, "auto" or "bic"
        ``K``; ``"auto"`` (the default) 20, or 3 per monotone stretch of a motion with more strokes
        (:mod:`lfd.learning.components`); ``"bic"`` fits every ``K`` in ``n_components_range`` and
        keeps the smallest BIC.
    n_components_range : list of two int
        ``[min, max]`` (inclusive) for ``"bic"``.
    reg_covar : float
        Smallest variance in any direction: after each M-step every covariance eigenvalue below it
        is raised to it, which keeps covariances positive definite and EM monotone
        (see :mod:`lfd.learning.mixture`).
    max_iter : int
        EM iterations at most.
    tol : float
        Stop when the mean log-likelihood per sample changes by less than this.
    init : {"motion", "time", "random"}
        Slices of equal progress, slices of equal duration, or random samples as initial means.
    max_samples : int or None
        EM runs on every k-th sample when there are more (the smallest such k; at least 10 samples
        per component are kept); None: on every sample. See :func:`lfd.learning.mixture.thinned`.
    random_state : int or None
        Seed of the ``"random"`` initialisation (the sliced ones are deterministic).

    Attributes
    ----------
    log_likelihood_history_ : list of float
        Mean log-likelihood per sample after each iteration (length ``n_iter_``); non-decreasing.
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **MixtureEstimator._parameter_constraints,
        "init": [Options(("time", "motion", "random"))],
    }

    def __init__(
        self,
        n_components: int | str = "auto",
        n_components_range: list[int] | tuple[int, int] = (4, 30),
        reg_covar: float = DEFAULT_REG_COVAR,
        max_iter: int = 200,
        tol: float = 1e-4,
        init: str = "motion",
        random_state: int | None = 0,
        max_samples: int | None = 2000,
    ) -> None:
        self.n_components = n_components
        self.n_components_range = n_components_range
        self.reg_covar = reg_covar
        self.max_iter = max_iter
        self.tol = tol
        self.init = init
        self.random_state = random_state
        self.max_samples = max_samples

    @property
    def log_likelihood_history_(self) -> list[float]:
        check_is_fitted(self, "model_")
        return list(self._history)

    def _initial(self, X: np.ndarray, k: int) -> MixtureModel:
        if self.init == "time":
            return time_sliced_init(X, k, self.reg_covar)
        if self.init == "motion":
            return motion_sliced_init(X, k, self.reg_covar)
        rng = np.random.default_rng(self.random_state)
        means = X[rng.choice(X.shape[0], size=k, replace=False)]
        cov = np.atleast_2d(np.cov(X, rowvar=False, bias=True))[None]
        return MixtureModel(np.full(k, 1.0 / k), means, np.repeat(floor_eigenvalues(cov, self.reg_covar), k, axis=0))

    def _e_step(self, model: MixtureModel, X: np.ndarray) -> tuple[np.ndarray, float]:
        """Responsibilities (n, K) and the mean log-likelihood per sample."""
        wlp = weighted_log_prob(model, X, type(self).__name__)
        norm = logsumexp(wlp, axis=1)
        return np.exp(wlp - norm[:, None]), float(norm.mean())

    def _m_step(self, resp: np.ndarray, X: np.ndarray) -> MixtureModel:
        n = X.shape[0]
        # the tiny floor keeps an emptied component finite (it then sits at the data origin with reg_covar)
        nk = resp.sum(axis=0) + 10.0 * np.finfo(float).eps
        means = resp.T @ X / nk[:, None]
        covs = np.empty((means.shape[0], X.shape[1], X.shape[1]))
        for k in range(means.shape[0]):  # one BLAS product per component (faster than stacked matmul)
            diff = X - means[k]
            covs[k] = (diff * resp[:, k : k + 1]).T @ diff / nk[k]
        # eigenvalue floor, not "+ reg_covar * I": the floor keeps EM monotone (see lfd.learning.mixture)
        return MixtureModel(nk / n, means, floor_eigenvalues(covs, self.reg_covar))

    def _fit_k(self, X: np.ndarray, n_components: int) -> FitResult:
        model = self._initial(X, n_components)
        resp, ll = self._e_step(model, X)
        history: list[float] = []
        converged = False
        for _ in range(self.max_iter):
            model = self._m_step(resp, X)
            resp, ll_new = self._e_step(model, X)
            history.append(ll_new)
            self._iterated(len(history))
            if abs(ll_new - ll) < self.tol:
                converged = True
                break
            ll = ll_new
        return FitResult(model, len(history), converged, history)
