"""The base of the GMM backends: data checks, the BIC choice of ``K``, the ``fit`` template.

A backend subclasses :class:`MixtureEstimator` and implements ``_fit_k(X, K)``,
the EM fit for one number of components. ``fit`` does the rest: parameter and
data checks, the BIC choice of ``K`` when ``n_components="bic"`` (see
:mod:`lfd.maths.gaussian`), and the fitted attributes of the :class:`lfd.stages.GMM` contract.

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
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError, ParameterError
from lfd.maths.gaussian import bic, log_likelihood, score_samples
from lfd.params import Interval
from lfd.stages import GMM, check_is_fitted
from lfd.types import MixtureModel

__all__ = ["DEFAULT_REG_COVAR", "check_data", "FitResult", "MixtureEstimator"]

DEFAULT_REG_COVAR = 1e-6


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

    # the hyper-parameters every backend's constructor sets
    n_components: int | str
    n_components_range: list[int] | tuple[int, int]
    reg_covar: float
    max_iter: int
    tol: float
    random_state: int | None

    n_components_: int | None = None
    n_iter_: int | None = None
    converged_: bool | None = None
    bic_: dict[int, float] | None = None

    def validate_params(self) -> None:
        """Declared checks, plus the shape of ``n_components_range``."""
        super().validate_params()
        rng = self.n_components_range
        ok = (
            len(rng) == 2
            and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in rng)
            and 1 <= rng[0] <= rng[1]
        )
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
            bics = {k: bic(scores[k], X.shape[0], k, X.shape[1]) for k in candidates}
            self.bic_ = bics
            best = min(candidates, key=lambda k: bics[k])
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
