"""The base of the GMM backends: data checks, the BIC choice of ``K``, the ``fit`` template.

A backend subclasses :class:`MixtureEstimator` and implements ``_fit_k(X, K)``,
the EM fit for one number of components. ``fit`` does the rest: parameter and
data checks, the BIC choice of ``K`` when ``n_components="bic"`` (see
:mod:`lfd.maths.gaussian`), the stroke-count choice when ``n_components="auto"`` (see
:mod:`lfd.learning.components`), and the fitted attributes of the :class:`lfd.stages.GMM` contract.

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

import logging
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from lfd.errors import DataError, ParameterError
from lfd.learning.components import MIN_SAMPLES_PER_COMPONENT, auto_components
from lfd.maths.gaussian import bic, score_samples
from lfd.params import Interval
from lfd.stages import GMM, check_is_fitted
from lfd.types import MixtureModel

log = logging.getLogger("lfd.gmm")

__all__ = ["DEFAULT_REG_COVAR", "MAX_MAGNITUDE", "check_data", "thinned", "FitResult", "MixtureEstimator"]

DEFAULT_REG_COVAR = 1e-6
MAX_MAGNITUDE = 1e100  # |x| beyond this: its square, in every covariance, overflows float64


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
    if np.asarray(X).dtype.kind not in "biuf":
        raise DataError(
            f"{owner}.fit expects real numbers in X, received dtype {np.asarray(X).dtype}: a float conversion would "
            "drop the imaginary part (or fail). Pass the real values."
        )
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
    if X.size and np.abs(X).max() > MAX_MAGNITUDE:
        row, col = (int(i) for i in np.unravel_index(int(np.argmax(np.abs(X))), X.shape))
        raise DataError(
            f"{owner}.fit received {float(X[row, col]):.6g} at row {row}, column {col}: expected values within "
            f"+-{MAX_MAGNITUDE:g}, whose squares stay finite. Check the units of the data (positions in metres, "
            "time in seconds)."
        )
    if X.shape[0] < n_components:
        raise DataError(
            f"{owner}.fit needs at least as many samples as components: expected n_samples >= {n_components}, "
            f"received {X.shape[0]}. Lower n_components (or n_components_range) or give more samples."
        )
    return X


def thinned(X: np.ndarray, max_samples: int | None, n_components: int) -> np.ndarray:
    """Every ``k``-th row of ``X`` (n, D), the smallest ``k`` that leaves at most ``max_samples`` rows.

    Demonstrations recorded at a controller's rate (125 Hz and more) are smooth on the scale of a
    Gaussian: EM on every fourth sample of the simulated cell's recordings reproduces them as
    closely (8.10 mm against 8.11 mm over 6 arms), four times faster. At least
    ``MIN_SAMPLES_PER_COMPONENT`` rows per component are kept. The rows of concatenated
    demonstrations are thinned alike, each demonstration keeping its share.
    """
    if max_samples is None or len(X) <= max_samples:
        return X
    step = -(-len(X) // max_samples)
    step = max(1, min(step, len(X) // (MIN_SAMPLES_PER_COMPONENT * n_components)))
    return X[::step]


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
        "n_components": [Interval(int, 1, None), "bic", "auto"],
        "n_components_range": [list],
        "reg_covar": [Interval(float, 0, None)],
        "max_iter": [Interval(int, 1, None)],
        "tol": [Interval(float, 0, None)],
        "random_state": [Interval(int, 0, None), None],
        "max_samples": [Interval(int, 1, None), None],
    }

    # the hyper-parameters every backend's constructor sets
    n_components: int | str
    n_components_range: list[int] | tuple[int, int]
    reg_covar: float
    max_iter: int
    tol: float
    random_state: int | None
    max_samples: int | None = None  # fit on every k-th row when X has more (see thinned)

    n_components_: int | None = None
    _report: Callable[[int], None] | None = None  # set by fit for the backend's EM (see _iterated)
    n_iter_: int | None = None
    converged_: bool | None = None
    bic_: dict[int, float] | None = None
    motion_pieces_: int | None = None  # n_components="auto": the monotone stretches counted (lfd.learning.components)
    n_components_scores_: dict[int, float] | None = None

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

    def fit(self, X: np.ndarray, progress: Callable[[int, int], None] | None = None) -> MixtureEstimator:
        """Fit the mixture on ``X`` of shape (n_samples, D); return ``self``.

        ``progress(done, total)``, if given, is called as EM iterates (see :meth:`_iterated`).
        A fit that breaks down numerically raises :class:`DataError`, never numpy's ``LinAlgError``.
        """
        self.validate_params()
        self.motion_pieces_ = None
        if self.n_components == "bic":
            candidates = list(range(int(self.n_components_range[0]), int(self.n_components_range[1]) + 1))
        elif self.n_components == "auto":
            X = check_data(X, type(self).__name__, 1)
            k, self.motion_pieces_ = auto_components(X)
            candidates = [k]
        else:
            candidates = [int(self.n_components)]
        X = thinned(check_data(X, type(self).__name__, max(candidates)), self.max_samples, max(candidates))
        from threadpoolctl import threadpool_limits

        total = len(candidates) * int(self.max_iter)
        fits: dict[int, FitResult] = {}
        # EM multiplies (n, D) by (D, D) matrices with D = 8: threaded BLAS only adds
        # synchronisation (10x slower on 2 cores next to numba's worker threads)
        with threadpool_limits(limits=1, user_api="blas"):
            for i, k in enumerate(candidates):
                base = i * int(self.max_iter)
                self._report = None if progress is None else (lambda it, b=base: progress(min(b + it, total), total))
                try:
                    fits[k] = self._fit_k(X, k)
                    model = fits[k].model
                    if not all(np.isfinite(a).all() for a in (model.priors, model.means, model.covariances)):
                        raise FloatingPointError("EM produced non-finite parameters")
                except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
                    if isinstance(exc, DataError):
                        raise
                    raise self._breakdown(X, k, exc) from exc
                finally:
                    self._report = None
                if progress is not None:
                    progress(base + int(self.max_iter), total)
        scores = {k: float(np.mean(self._score_samples(f.model, X))) for k, f in fits.items()}
        bics = {k: bic(scores[k], X.shape[0], k, X.shape[1]) for k in candidates}
        self.n_components_scores_ = bics  # K -> BIC (lower is better), also for a fixed K
        if self.n_components == "bic":
            self.bic_ = bics
            best = min(candidates, key=lambda k: bics[k])
            if len(candidates) > 1 and best in (candidates[0], candidates[-1]):
                side, wider = (
                    ("top", [candidates[0], 2 * candidates[-1]])
                    if best == candidates[-1]
                    else ("bottom", [max(1, candidates[0] // 2), candidates[-1]])
                )
                log.warning(
                    "n_components=bic chose K=%d, the %s of n_components_range %s: the data may want %s components "
                    "than the range allows. Widen it, e.g. gmm.n_components_range=%s.",
                    best,
                    side,
                    [candidates[0], candidates[-1]],
                    "more" if side == "top" else "fewer",
                    wider,
                )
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

    def _iterated(self, iteration: int) -> None:
        """A backend's EM calls this after each iteration (1, 2, ...): it feeds ``fit``'s ``progress``."""
        report = getattr(self, "_report", None)
        if report is not None and (iteration % 5 == 0 or iteration == 1):  # a bar needs no more
            report(iteration)

    def _breakdown(self, X: np.ndarray, k: int, exc: BaseException) -> DataError:
        """The :class:`DataError` of an EM that broke down numerically (a singular covariance, an overflow)."""
        spread = np.ptp(X, axis=0)
        return DataError(
            f"{type(self).__name__} could not fit {k} components to X of shape {X.shape}: {type(exc).__name__}: "
            f"{exc}. Expected data on which EM stays finite and every covariance positive definite, received "
            f"columns spanning {np.array2string(spread, precision=3)}. Raise reg_covar (gmm.reg_covar=1e-4), lower "
            "n_components, or check the data's units and outliers."
        )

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
        return self._score_samples(self.model_, X)

    def _score_samples(self, model: MixtureModel, X: np.ndarray) -> np.ndarray:
        """Log-density (n,) of ``model`` at the rows of checked ``X``; a backend on a manifold overrides it."""
        return score_samples(model, X)

    def score(self, X: np.ndarray) -> float:
        """Mean log-likelihood per sample of ``X`` (n, D) under the fitted mixture."""
        return float(np.mean(self.score_samples(X)))
