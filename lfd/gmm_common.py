"""What every GMM backend shares: data checks, Gaussian log-densities, BIC, the ``fit`` template.

A backend subclasses :class:`MixtureEstimator` and implements ``_fit_k(X, K)``,
the EM fit for one number of components. ``fit`` does the rest: parameter and
data checks, the BIC choice of ``K`` when ``n_components="bic"``, and the
fitted attributes of the :class:`lfd.stages.GMM` contract.

Regularisation (``reg_covar``)
------------------------------
``reg_covar`` keeps every covariance positive definite after each M-step, even
when a dimension is constant (common for the quaternion components of a
demonstration that never rotates). It is an absolute variance in the units of
the data: the default ``1e-6`` is a standard-deviation floor of 1 mm for
positions in metres and 0.001 for quaternion components, far below what a
human demonstration varies by. The two backends apply it differently:

- ``gmm=sklearn`` adds it to the diagonal (scikit-learn's own rule). That
  update is not a maximiser of the EM objective, so the log-likelihood can dip
  by tiny amounts between iterations.
- ``gmm=numpy`` raises every eigenvalue below ``reg_covar`` to ``reg_covar``
  (:func:`floor_eigenvalues`). This is the exact maximum-likelihood update over
  the covariances whose eigenvalues are all at least ``reg_covar``, so EM's
  guarantee holds: the log-likelihood never decreases.

BIC
---
``BIC(K) = -2 * n * mean_log_likelihood + p(K) * ln(n)`` with ``n`` samples and,
for full covariances in ``D`` dimensions,
``p(K) = (K - 1) + K * D + K * D * (D + 1) / 2`` free parameters
(priors summing to one, means, symmetric covariances). The smallest BIC wins.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError, ParameterError
from lfd.params import Interval
from lfd.stages import GMM, check_is_fitted
from lfd.types import MixtureModel

DEFAULT_REG_COVAR = 1e-6
LOG_2PI = float(np.log(2.0 * np.pi))


# ---------------------------------------------------------------- data checks


def check_data(X: Any, owner: str, n_components: int) -> np.ndarray:
    """``X`` as a float64 (n, D) array; :class:`DataError` if it cannot be fitted.

    Parameters
    ----------
    X : array-like, shape (n, D)
    owner : str
        The estimator's class name, for the message.
    n_components : int
        The largest K that will be fitted: there must be at least that many samples.
    """
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2:
        raise DataError(
            f"{owner}.fit expects X as a 2-D array (n_samples, n_dims), received an array of shape {X.shape}. "
            "Stack the samples as rows, e.g. X = np.column_stack([t, pose])."
        )
    bad = ~np.isfinite(X)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        raise DataError(
            f"{owner}.fit expects finite numbers in X, received {float(X[row, col])!r} at row {row}, column {col}. "
            "Drop or interpolate the broken samples before fitting."
        )
    if X.shape[0] < n_components:
        raise DataError(
            f"{owner}.fit needs at least as many samples as components: expected n_samples >= {n_components}, "
            f"received {X.shape[0]}. Lower n_components (or n_components_range) or give more samples."
        )
    return X


# ------------------------------------------------------------- Gaussian maths


def precision_cholesky(covariances: np.ndarray, owner: str = "GMM") -> np.ndarray:
    """Upper-triangular ``U_k`` with ``U_k U_k^T = Sigma_k^-1``, shape (K, D, D).

    Raises :class:`DataError` when a covariance is not positive definite.
    """
    try:
        chol = np.linalg.cholesky(covariances)
    except np.linalg.LinAlgError:
        raise DataError(
            f"{owner}: a covariance matrix is not positive definite (a dimension is constant or the data "
            "collapsed onto a lower-dimensional set): expected positive definite covariances, received a "
            "singular one. Raise reg_covar (e.g. gmm.reg_covar=1e-6) or lower n_components."
        ) from None
    eye = np.eye(covariances.shape[-1])
    # inv(L)^T: the Mahalanobis distance becomes one matrix product per component
    return np.swapaxes(np.linalg.solve(chol, eye), -1, -2)


def log_gaussian(X: np.ndarray, means: np.ndarray, covariances: np.ndarray, owner: str = "GMM") -> np.ndarray:
    """Log-density of every sample under every Gaussian.

    Parameters
    ----------
    X : ndarray, shape (n, D)
    means : ndarray, shape (K, D)
    covariances : ndarray, shape (K, D, D)

    Returns
    -------
    ndarray, shape (n, K)
        ``log N(X_i | mu_k, Sigma_k)``.
    """
    prec = precision_cholesky(covariances, owner)  # (K, D, D)
    # log|Sigma|^(-1/2) = sum log diag(U)
    half_logdet = np.log(np.diagonal(prec, axis1=-2, axis2=-1)).sum(axis=-1)  # (K,)
    # one BLAS product per component: numpy's stacked matmul is several times slower for small D
    maha = np.empty((X.shape[0], means.shape[0]))
    for k in range(means.shape[0]):
        y = (X - means[k]) @ prec[k]  # (n, D) whitened residuals
        maha[:, k] = np.einsum("ij,ij->i", y, y)
    return -0.5 * (X.shape[1] * LOG_2PI + maha) + half_logdet[None, :]


def logsumexp(a: np.ndarray, axis: int) -> np.ndarray:
    """``log(sum(exp(a)))`` along ``axis`` without overflow or underflow."""
    peak = np.max(a, axis=axis, keepdims=True)
    peak = np.where(np.isfinite(peak), peak, 0.0)
    return np.squeeze(peak, axis=axis) + np.log(np.sum(np.exp(a - peak), axis=axis))


def weighted_log_prob(model: MixtureModel, X: np.ndarray, owner: str = "GMM") -> np.ndarray:
    """``log pi_k + log N(X_i | k)``, shape (n, K)."""
    with np.errstate(divide="ignore"):  # a prior of exactly 0 is log 0 = -inf, which logsumexp handles
        log_priors = np.log(model.priors)
    return log_gaussian(X, model.means, model.covariances, owner) + log_priors[None, :]


def score_samples(model: MixtureModel, X: np.ndarray) -> np.ndarray:
    """Log of the mixture density (paper eq. 3) at every sample, shape (n,)."""
    return logsumexp(weighted_log_prob(model, np.asarray(X, dtype=np.float64)), axis=1)


def log_likelihood(model: MixtureModel, X: np.ndarray) -> float:
    """Mean log-likelihood per sample of ``X`` (n, D) under ``model``."""
    return float(np.mean(score_samples(model, X)))


def n_parameters(n_components: int, n_dims: int) -> int:
    """Free parameters of a full-covariance mixture: ``(K-1) + K*D + K*D*(D+1)/2``."""
    k, d = n_components, n_dims
    return (k - 1) + k * d + k * d * (d + 1) // 2


def bic(mean_log_likelihood: float, n_samples: int, n_components: int, n_dims: int) -> float:
    """Bayesian information criterion ``-2 n mean_ll + p ln n``; lower is better."""
    return -2.0 * n_samples * mean_log_likelihood + n_parameters(n_components, n_dims) * np.log(n_samples)


def floor_eigenvalues(covariances: np.ndarray, floor: float) -> np.ndarray:
    """Covariances (K, D, D) with every eigenvalue raised to at least ``floor``.

    For a sample covariance ``S = V diag(s) V^T`` the maximiser of the Gaussian
    likelihood over ``{Sigma : Sigma >= floor * I}`` is ``V diag(max(s, floor)) V^T``.
    """
    sym = 0.5 * (covariances + np.swapaxes(covariances, -1, -2))
    vals, vecs = np.linalg.eigh(sym)
    if floor <= 0.0 or vals.min() >= floor:
        return sym
    vals = np.maximum(vals, floor)
    return np.einsum("kij,kj,klj->kil", vecs, vals, vecs)


def time_sliced_init(X: np.ndarray, n_components: int, reg_covar: float) -> MixtureModel:
    """Initial mixture from ``K`` equal slices of the data along time (column 0), as pbdlib does.

    Parameters
    ----------
    X : ndarray, shape (n, D)
    n_components : int

    Returns
    -------
    MixtureModel
        Equal priors; each slice's mean and (biased) covariance, eigenvalues floored at ``reg_covar``.
    """
    order = np.argsort(X[:, 0], kind="stable")
    return _mixture_of_slices(np.array_split(X[order], n_components), reg_covar)


def _mixture_of_slices(slices: list[np.ndarray], reg_covar: float) -> MixtureModel:
    """Equal priors, and each slice's mean and (biased) covariance with eigenvalues floored at ``reg_covar``."""
    d = slices[0].shape[1]
    means = np.stack([piece.mean(axis=0) for piece in slices])
    covs = np.stack([np.cov(piece, rowvar=False, bias=True).reshape(d, d) for piece in slices])
    return MixtureModel(np.full(len(slices), 1.0 / len(slices)), means, floor_eigenvalues(covs, reg_covar))


def motion_sliced_init(X: np.ndarray, n_components: int, reg_covar: float) -> MixtureModel:
    """Like :func:`time_sliced_init`, with slices of equal *progress* instead of equal duration.

    Progress is half elapsed time, half distance travelled by the mean path
    (columns 1:, averaged over the samples that share a time stamp, as the
    aligned demonstrations do). Each slice is still a contiguous stretch of
    time, but a stretch where the arm waits gets fewer components and a grasp
    or a turn gets more: with an arm that holds still while the other one
    works, plain time slices spend half of ``K`` on the wait.

    Parameters
    ----------
    X : ndarray, shape (n, D)
        Column 0 is time.
    n_components : int

    Returns
    -------
    MixtureModel
        As :func:`time_sliced_init`; falls back to it where a slice would hold fewer than 2 samples.
    """
    order = np.argsort(X[:, 0], kind="stable")
    Xs = X[order]
    stamps, group = np.unique(Xs[:, 0], return_inverse=True)
    if X.shape[1] < 2 or len(stamps) < 2:
        return time_sliced_init(X, n_components, reg_covar)
    mean_path = np.zeros((len(stamps), X.shape[1] - 1))
    np.add.at(mean_path, group, Xs[:, 1:])
    mean_path /= np.bincount(group)[:, None]
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(mean_path, axis=0), axis=1))])
    elapsed = (stamps - stamps[0]) / (stamps[-1] - stamps[0])
    moved = travelled / travelled[-1] if travelled[-1] > 0 else elapsed  # nothing moves: plain time slices
    progress = 0.5 * elapsed + 0.5 * moved
    bounds = np.searchsorted(progress[group], np.linspace(0.0, 1.0, n_components + 1)[1:-1], side="right")
    slices = np.split(Xs, bounds)
    if min(len(piece) for piece in slices) < 2:
        return time_sliced_init(X, n_components, reg_covar)
    return _mixture_of_slices(slices, reg_covar)


# ------------------------------------------------------------- fit template


@dataclass
class FitResult:
    """What a backend's EM returns for one ``K``."""

    model: MixtureModel
    n_iter: int
    converged: bool
    history: list[float] = field(default_factory=list)


class MixtureEstimator(GMM):
    """Base of the GMM backends: checks, BIC choice of ``K``, fitted attributes.

    After ``fit``: ``model_`` (MixtureModel), ``log_likelihood_`` (mean per sample),
    ``n_components_``, ``n_iter_``, ``converged_``, and ``bic_`` (dict K -> BIC,
    only when ``n_components="bic"``, else None).
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_components": [Interval(int, 1, None), "bic"],
        "n_components_range": [list],
        "reg_covar": [Interval(float, 0, None)],
        "max_iter": [Interval(int, 1, None)],
        "tol": [Interval(float, 0, None)],
        "random_state": [Interval(int, 0, None), None],
    }

    n_components_: int | None = None
    n_iter_: int | None = None
    converged_: bool | None = None
    bic_: dict[int, float] | None = None

    def validate_params(self) -> None:
        """Declared checks, plus the shape of ``n_components_range``."""
        super().validate_params()
        rng = self.n_components_range
        ok = (len(rng) == 2 and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in rng)
              and 1 <= rng[0] <= rng[1])
        if not ok:
            raise ParameterError(
                f"The 'n_components_range' parameter of {type(self).__name__} must be a list [min, max] of two "
                f"ints with 1 <= min <= max. Got {list(rng)!r} instead."
            )

    @abstractmethod
    def _fit_k(self, X: np.ndarray, n_components: int) -> FitResult:
        """EM for one number of components on checked data ``X`` (n, D)."""

    def fit(self, X: np.ndarray) -> MixtureEstimator:
        """Fit the mixture on ``X`` of shape (n_samples, D); return ``self``."""
        self.validate_params()
        if self.n_components == "bic":
            candidates = list(range(int(self.n_components_range[0]), int(self.n_components_range[1]) + 1))
        else:
            candidates = [int(self.n_components)]
        X = check_data(X, type(self).__name__, max(candidates))
        from threadpoolctl import threadpool_limits

        # EM multiplies (n, D) by (D, D) matrices with D = 8: threaded BLAS only adds
        # synchronisation (10x slower on 2 cores next to numba's worker threads)
        with threadpool_limits(limits=1, user_api="blas"):
            fits = {k: self._fit_k(X, k) for k in candidates}
        scores = {k: log_likelihood(f.model, X) for k, f in fits.items()}
        if self.n_components == "bic":
            self.bic_ = {k: bic(scores[k], X.shape[0], k, X.shape[1]) for k in candidates}
            best = min(candidates, key=lambda k: self.bic_[k])
        else:
            self.bic_ = None
            best = candidates[0]
        chosen = fits[best]
        self.model_ = chosen.model
        self.log_likelihood_ = scores[best]
        self.n_components_ = best
        self.n_iter_ = chosen.n_iter
        self.converged_ = chosen.converged
        self._history = chosen.history
        return self

    def score_samples(self, X: np.ndarray) -> np.ndarray:
        """Log-density of the fitted mixture at every row of ``X`` (n, D), shape (n,)."""
        check_is_fitted(self, "model_")
        X = check_data(X, type(self).__name__, 0)
        d = self.model_.means.shape[1]
        if X.shape[1] != d:
            raise DataError(
                f"{type(self).__name__} was fitted on {d} dimensions: expected X with {d} columns, received "
                f"{X.shape[1]}. Pass samples laid out like the training data."
            )
        return score_samples(self.model_, X)

    def score(self, X: np.ndarray) -> float:
        """Mean log-likelihood per sample of ``X`` (n, D) under the fitted mixture."""
        return float(np.mean(self.score_samples(X)))
