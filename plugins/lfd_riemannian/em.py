"""``gmm=riemannian``: a Gaussian mixture over ``[t, position] x unit quaternion``, fitted in tangent spaces.

As in pbdlib and riepybdlib: every component has a mean on the manifold (a unit quaternion
for the orientation) and a covariance in the tangent space at that mean (see
:mod:`lfd.maths.manifold`). The E-step evaluates each sample's tangent vector at each mean
under that component's Gaussian; the M-step moves each mean by a weighted Gauss-Newton step
towards the weighted Karcher mean (one step per M-step, which EM iterates) and takes the
covariance of the tangent vectors there. The
orientation of a sample is thus measured by its rotation angle from the mean, not by the
difference of quaternion components: ``q`` and ``-q`` are one point, and demonstrations that
turn through 180 degrees or more need no hemisphere. The fitted ``model_`` is a
:class:`lfd.maths.manifold.ManifoldMixture`, which ``learned_trajectory`` regresses on the manifold.
"""

from __future__ import annotations

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.learning.mixture import DEFAULT_REG_COVAR, FitResult, MixtureEstimator
from lfd.maths.gaussian import floor_eigenvalues, logsumexp, motion_sliced_init, weighted_log_prob
from lfd.maths.manifold import ManifoldMixture, exp_map, log_map
from lfd.types import MixtureModel


class RiemannianGMM(MixtureEstimator):
    """Gaussian mixture on R^4 x S^3 fitted by tangent-space EM.

    Parameters
    ----------
    n_components : int, "auto" or "bic"
        As for ``gmm=numpy``.
    n_components_range : list of two int
        ``[min, max]`` (inclusive) for ``"bic"``.
    reg_covar : float
        Smallest variance in any tangent direction (eigenvalue floor), in m^2, s^2 and rad^2.
    max_iter : int
        EM iterations at most.
    tol : float
        Stop when the mean log-likelihood per sample changes by less than this.
    max_samples : int or None
        EM runs on every k-th sample when there are more (the smallest such k; at least 10 samples
        per component are kept); None: on every sample. See :func:`lfd.learning.mixture.thinned`.
    random_state : int or None
        Unused (the initial mixture is sliced along the motion); kept for a common interface.
    """

    def __init__(
        self,
        n_components: int | str = "auto",
        n_components_range: list[int] | tuple[int, int] = (4, 30),
        reg_covar: float = DEFAULT_REG_COVAR,
        max_iter: int = 100,
        tol: float = 1e-4,
        random_state: int | None = 0,
        max_samples: int | None = 2000,
    ) -> None:
        self.n_components = n_components
        self.n_components_range = n_components_range
        self.reg_covar = reg_covar
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state
        self.max_samples = max_samples

    def _points(self, X: np.ndarray) -> np.ndarray:
        if X.shape[1] != 8:
            raise DataError(
                f"RiemannianGMM.fit needs samples [t, x, y, z, qx, qy, qz, qw]: expected X with 8 columns, received "
                f"{X.shape[1]}. Fit it on np.column_stack([t, pose]), or use gmm=numpy for other data."
            )
        norm = np.linalg.norm(X[:, 4:], axis=1)
        if (norm < 1e-6).any():
            row = int(np.argmax(norm < 1e-6))
            raise DataError(
                f"RiemannianGMM.fit needs unit quaternions in columns 4-7: received a quaternion of norm "
                f"{norm[row]:.3g} at row {row}. Fix or drop that sample."
            )
        return np.column_stack([X[:, :4], X[:, 4:] / norm[:, None]])

    def _tangent(self, means: np.ndarray, P: np.ndarray) -> np.ndarray:
        """Tangent vectors (K, n, 7) of every sample at every mean."""
        return log_map(means[:, None, :], P[None, :, :])

    def _weighted_log_prob(self, model: ManifoldMixture, P: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """(n, K): log pi_k + log N(log_mu_k(p); 0, Sigma_k); ``u`` (K, n, 7): the tangent vectors, if known."""
        u = self._tangent(model.means, P) if u is None else u
        chol = np.linalg.cholesky(model.tangent_covariances)  # (K, 7, 7)
        inv = np.linalg.inv(chol)  # (K, 7, 7): one inverse per component, not a solve per sample
        z = u @ np.swapaxes(inv, -1, -2)  # (K, n, 7): rows L^-1 u
        log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
        log_n = -0.5 * (np.sum(z**2, axis=-1) + log_det[:, None] + 7 * np.log(2.0 * np.pi))
        return (log_n + np.log(model.priors)[:, None]).T

    def _m_step(
        self, resp: np.ndarray, P: np.ndarray, means: np.ndarray, u: np.ndarray
    ) -> tuple[ManifoldMixture, np.ndarray]:
        """One Gauss-Newton step of every weighted Karcher mean from the tangent vectors ``u`` (K, n, 7) at the
        old means, then the covariances at the new ones; returns the model and its tangent vectors."""
        nk = resp.sum(axis=0) + 10.0 * np.finfo(float).eps
        weights = resp / nk  # (n, K), columns sum to 1
        w = weights.T[:, :, None]  # (K, n, 1)
        means = exp_map(means, np.sum(w * u, axis=1))
        u = self._tangent(means, P)
        covs = np.swapaxes(w * u, 1, 2) @ u  # (K, 7, 7), one BLAS product per component
        return ManifoldMixture.from_tangent(nk / len(P), means, floor_eigenvalues(covs, self.reg_covar)), u

    def _initial_means(self, P: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Responsibilities (n, K) of the motion-sliced Euclidean start, and its means on the manifold."""
        start: MixtureModel = motion_sliced_init(P, k, self.reg_covar)
        wlp = weighted_log_prob(start, P, type(self).__name__)
        resp = np.exp(wlp - logsumexp(wlp, axis=1)[:, None])
        means = np.column_stack([start.means[:, :4], quat.normalize(start.means[:, 4:])])
        return resp, means

    def _fit_k(self, X: np.ndarray, n_components: int) -> FitResult:
        P = self._points(X)
        resp, means = self._initial_means(P, n_components)
        model, u = self._m_step(resp, P, means, self._tangent(means, P))
        history: list[float] = []
        ll = -np.inf
        converged = False
        for _ in range(self.max_iter):
            wlp = self._weighted_log_prob(model, P, u)
            norm = logsumexp(wlp, axis=1)
            ll_new = float(norm.mean())
            history.append(ll_new)
            self._iterated(len(history))
            if abs(ll_new - ll) < self.tol:
                converged = True
                break
            ll = ll_new
            model, u = self._m_step(np.exp(wlp - norm[:, None]), P, model.means, u)
        return FitResult(model, len(history), converged, history)

    def _score_samples(self, model: MixtureModel, X: np.ndarray) -> np.ndarray:
        assert isinstance(model, ManifoldMixture)
        return logsumexp(self._weighted_log_prob(model, self._points(X)), axis=1)
