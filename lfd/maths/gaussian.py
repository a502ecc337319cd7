"""Gaussian mixture maths in plain numpy: log-densities, likelihood, BIC, eigenvalue floors, initial mixtures.

BIC
---
``BIC(K) = -2 * n * mean_log_likelihood + p(K) * ln(n)`` with ``n`` samples and,
for full covariances in ``D`` dimensions,
``p(K) = (K - 1) + K * D + K * D * (D + 1) / 2`` free parameters
(priors summing to one, means, symmetric covariances). The smallest BIC wins.

Initial mixtures
----------------
:func:`time_sliced_init` cuts the data into ``K`` slices of equal duration (pbdlib's
rule); :func:`motion_sliced_init` into ``K`` slices of equal *progress* (half time, half
distance travelled). Both give each slice's mean and covariance, with equal priors.
"""

from __future__ import annotations

import numpy as np

from lfd.errors import DataError
from lfd.types import MixtureModel

__all__ = [
    "LOG_2PI",
    "precision_cholesky",
    "log_gaussian",
    "logsumexp",
    "weighted_log_prob",
    "score_samples",
    "log_likelihood",
    "n_parameters",
    "bic",
    "floor_eigenvalues",
    "time_sliced_init",
    "motion_sliced_init",
]

LOG_2PI = float(np.log(2.0 * np.pi))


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
