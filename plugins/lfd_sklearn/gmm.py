"""``gmm=sklearn``: :class:`sklearn.mixture.GaussianMixture` with full covariances.

scikit-learn is imported inside ``fit``, so that registering this plugin stays cheap.
"""

from __future__ import annotations

import warnings
from typing import Any, ClassVar

import numpy as np

from lfd.learning.mixture import DEFAULT_REG_COVAR, FitResult, MixtureEstimator
from lfd.maths.gaussian import time_sliced_init
from lfd.params import Interval, Options
from lfd.types import MixtureModel

SKLEARN_INITS = ("kmeans", "k-means++", "random", "random_from_data")


class SklearnGMM(MixtureEstimator):
    """Gaussian mixture fitted by scikit-learn's EM (paper eq. 3).

    Parameters
    ----------
    n_components : int, "auto" or "bic"
        ``K``; ``"auto"`` (the default) 20, or 3 per monotone stretch of a motion with more strokes
        (:mod:`lfd.learning.components`); ``"bic"`` fits every ``K`` in ``n_components_range`` and
        keeps the smallest BIC.
    n_components_range : list of two int
        ``[min, max]`` (inclusive) for ``"bic"``.
    reg_covar : float
        Added to the diagonal of every covariance after each M-step (scikit-learn's rule,
        see :mod:`lfd.learning.mixture`).
    max_iter : int
        EM iterations at most, per initialisation.
    tol : float
        Stop when the lower bound per sample changes by less than this.
    n_init : int
        Initialisations tried; the best is kept. Ignored by ``init="time"``, which is deterministic.
    init : {"kmeans", "k-means++", "random", "random_from_data", "time"}
        scikit-learn's ``init_params``, or ``"time"``: pbdlib's time-sliced initialisation
        (``gmm=numpy``'s ``init=time``; its default is ``motion``), passed as ``means_init``,
        ``weights_init``, ``precisions_init``.
    max_samples : int or None
        EM runs on every k-th sample when there are more (the smallest such k; at least 10 samples
        per component are kept); None: on every sample. See :func:`lfd.learning.mixture.thinned`.
    random_state : int or None
        Seed of the initialisation.
    """

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **MixtureEstimator._parameter_constraints,
        "n_init": [Interval(int, 1, None)],
        "init": [Options((*SKLEARN_INITS, "time"))],
    }

    def __init__(
        self,
        n_components: int | str = "auto",
        n_components_range: list[int] | tuple[int, int] = (4, 30),
        reg_covar: float = DEFAULT_REG_COVAR,
        max_iter: int = 200,
        tol: float = 1e-4,
        n_init: int = 1,
        init: str = "kmeans",
        random_state: int | None = 0,
        max_samples: int | None = 2000,
    ) -> None:
        self.n_components = n_components
        self.n_components_range = n_components_range
        self.reg_covar = reg_covar
        self.max_iter = max_iter
        self.tol = tol
        self.n_init = n_init
        self.init = init
        self.random_state = random_state
        self.max_samples = max_samples

    def _fit_k(self, X: np.ndarray, n_components: int) -> FitResult:
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.mixture import GaussianMixture

        extra: dict[str, Any] = {"init_params": self.init, "n_init": self.n_init}
        if self.init == "time":
            start = time_sliced_init(X, n_components, self.reg_covar)
            extra = {
                "n_init": 1,
                "weights_init": start.priors,
                "means_init": start.means,
                "precisions_init": np.linalg.inv(start.covariances),
            }
        gm = GaussianMixture(
            n_components=n_components,
            covariance_type="full",
            reg_covar=self.reg_covar,
            max_iter=self.max_iter,
            tol=self.tol,
            random_state=self.random_state,
            **extra,
        )
        with warnings.catch_warnings():
            # not converging is reported through converged_, not as a warning (stages do no logging)
            warnings.simplefilter("ignore", ConvergenceWarning)
            gm.fit(X)
        model = MixtureModel(gm.weights_, gm.means_, gm.covariances_)
        return FitResult(model, int(gm.n_iter_), bool(gm.converged_))
