"""``gmm=tpgmm``: EM for a task-parameterised GMM, every component a Gaussian per frame (pbdlib's tensor GMM).

Each demonstration's samples ``[t, pose]`` are seen from each of its frames (the arm's start, the
objects its grasps use: :func:`lfd.learning.frames.demonstration_frames`), ``x_j = A_j^T (x - b_j)``.
A component is responsible for a sample as ``pi_k prod_j N(x_j | mu_kj, Sigma_kj)``: one E-step over all
frames, one M-step per frame (weighted means and covariances, eigenvalues floored at ``reg_covar``).
The initial mixture is ``K`` equal slices along time (seeded by nothing random). ``fit(X)`` alone, without
frames, is a plain GMM (one frame, the world). The fitted ``model_`` is a
:class:`lfd.maths.tp.FramedMixture`: its GMR in the reference demonstration's frames is the learned
trajectory (:func:`lfd.maths.gmr.learned_trajectory`), and :func:`lfd.learning.tp.reproduce_in_scene` the
one in a new scene.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.learning.components import auto_components
from lfd.learning.frames import to_frame
from lfd.learning.mixture import DEFAULT_REG_COVAR, FitResult, MixtureEstimator, check_data, thinned
from lfd.learning.poses import chordal_mean
from lfd.maths.gaussian import floor_eigenvalues, log_gaussian, logsumexp
from lfd.maths.tp import FramedMixture, affine
from lfd.stages import FramedGMM
from lfd.types import MixtureModel


class TaskParameterisedGMM(MixtureEstimator, FramedGMM):
    """Task-parameterised Gaussian mixture over ``[t, pose]`` seen from each demonstration's frames.

    Parameters
    ----------
    n_components : int, "auto" or "bic"
        ``K``, as for ``gmm=numpy`` (``"bic"``: the smallest BIC of the joint likelihood over the frames).
    n_components_range : list of two int
    reg_covar : float
        Smallest variance in any direction of every frame's covariance (eigenvalue floor).
    max_iter : int
    tol : float
        Stop when the mean log-likelihood per sample changes by less than this.
    random_state : int or None
        Kept for the slot's habits; the time-sliced start is deterministic.
    max_samples : int or None
        EM on every k-th sample when there are more.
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

    # ------------------------------------------------------------------ plain fit (one frame: the world)
    def _fit_k(self, X: np.ndarray, n_components: int) -> FitResult:
        means, covs, priors, n_iter, converged, history = self._em(X[:, None, :], n_components)
        return FitResult(MixtureModel(priors, means[:, 0], covs[:, 0]), n_iter, converged, history)

    # ------------------------------------------------------------------ framed fit
    def fit_frames(
        self, X: np.ndarray, lengths: Sequence[int], frames: np.ndarray, names: Sequence[str]
    ) -> TaskParameterisedGMM:
        """Fit on ``X`` (n, 8), demonstrations of ``lengths`` rows each, seen from ``frames`` (N, F, 7)."""
        self.validate_params()
        X = check_data(X, type(self).__name__, 1)
        frames, lengths = np.asarray(frames, dtype=np.float64), [int(n) for n in lengths]
        if X.shape[1] != 8 or frames.ndim != 3 or frames.shape[0] != len(lengths) or frames.shape[2] != 7:
            raise DataError(
                f"{type(self).__name__}.fit_frames expects X (n, 8) [t, pose] and frames (N, F, 7) for N "
                f"demonstrations, received X {X.shape}, frames {frames.shape} and {len(lengths)} lengths. Pass "
                "one row of frame poses per demonstration (lfd.learning.frames.demonstration_frames)."
            )
        if sum(lengths) != len(X) or len(names) != frames.shape[1]:
            raise DataError(
                f"{type(self).__name__}.fit_frames: the lengths must add up to X's {len(X)} rows and there must "
                f"be one name per frame ({frames.shape[1]}), received lengths summing to {sum(lengths)} and "
                f"{len(names)} names. Pass each demonstration's row count and the frames' names."
            )
        local = self._local(X, lengths, frames)  # (n, F, 8)
        if self.n_components == "auto":
            candidates = [auto_components(X)[0]]
        elif self.n_components == "bic":
            candidates = list(range(int(self.n_components_range[0]), int(self.n_components_range[1]) + 1))
        else:
            candidates = [int(self.n_components)]
        rows = thinned(np.arange(len(X))[:, None], self.max_samples, max(candidates))[:, 0].astype(int)
        fits = {k: self._em(local[rows], k) for k in candidates}
        scores = {k: self._mean_ll(local[rows], *fits[k][:3]) for k in candidates}
        n_par = {k: k * frames.shape[1] * (8 + 36) + k - 1 for k in candidates}
        # BIC of the joint likelihood: every frame's means and covariances count
        bics = {k: -2.0 * scores[k] * len(rows) + n_par[k] * np.log(len(rows)) for k in candidates}
        best = min(candidates, key=lambda k: bics[k])
        means, covs, priors, n_iter, converged, history = fits[best]
        # the base mixture: the world frame's (a plain GMM of the data), else frame 0 mapped by the reference
        j = list(names).index("world") if "world" in names else 0
        A, b = affine(frames[0, j])
        mean, cov = means[:, j] @ A.T + b, A @ covs[:, j] @ A.T
        self.model_ = FramedMixture(priors, mean, cov, means, covs, tuple(names), frames[0])
        self.log_likelihood_ = scores[best]
        self.n_components_, self.n_iter_, self.converged_ = best, n_iter, converged
        self.bic_ = bics if self.n_components == "bic" else None
        self.n_components_scores_ = bics
        self._history = history
        return self

    @staticmethod
    def _local(X: np.ndarray, lengths: list[int], frames: np.ndarray) -> np.ndarray:
        """Every row seen from its demonstration's frames, (n, F, 8); each frame's quaternions in one hemisphere."""
        bounds = np.cumsum([0, *lengths])
        local = np.empty((len(X), frames.shape[1], 8))
        for i in range(len(lengths)):
            rows = slice(bounds[i], bounds[i + 1])
            for j in range(frames.shape[1]):
                local[rows, j] = to_frame(X[rows], frames[i, j])
                local[rows, j, 4:] = quat.make_continuous(local[rows, j, 4:])
        for j in range(frames.shape[1]):
            anchor = chordal_mean([local[bounds[i] : bounds[i + 1], j, 4:] for i in range(len(lengths))])
            for i in range(len(lengths)):
                rows = slice(bounds[i], bounds[i + 1])
                local[rows, j, 4:] = quat.to_hemisphere(local[rows, j, 4:], anchor)
        return local

    # ------------------------------------------------------------------ EM over frames
    def _log_prob(self, local: np.ndarray, means: np.ndarray, covs: np.ndarray, priors: np.ndarray) -> np.ndarray:
        """``log pi_k + sum_j log N(x_j | mu_kj, Sigma_kj)``, (n, K)."""
        out = np.log(np.maximum(priors, 1e-300))[None, :]
        for j in range(local.shape[1]):
            out = out + log_gaussian(local[:, j], means[:, j], covs[:, j], type(self).__name__)
        return out

    def _mean_ll(self, local: np.ndarray, means: np.ndarray, covs: np.ndarray, priors: np.ndarray) -> float:
        return float(logsumexp(self._log_prob(local, means, covs, priors), axis=1).mean())

    def _em(self, local: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, bool, list[float]]:
        """EM on ``local`` (n, F, D): means (K, F, D), covariances (K, F, D, D), priors (K,), iterations, history."""
        n, n_frames, d = local.shape
        if n < k:
            raise DataError(
                f"{type(self).__name__}.fit needs at least as many samples as components: expected n_samples >= "
                f"{k}, received {n}. Lower n_components or give more samples."
            )
        slices = np.array_split(np.argsort(local[:, 0, 0], kind="stable"), k)
        resp = np.zeros((n, k))
        for c, rows in enumerate(slices):
            resp[rows, c] = 1.0
        history: list[float] = []
        converged, ll = False, -np.inf
        for _ in range(int(self.max_iter)):
            nk = resp.sum(axis=0) + 10.0 * np.finfo(float).eps
            means = np.einsum("nk,nfd->kfd", resp, local) / nk[:, None, None]
            covs = np.empty((k, n_frames, d, d))
            for c in range(k):
                diff = local - means[c][None]  # (n, F, D)
                covs[c] = np.einsum("nfd,nfe->fde", diff * resp[:, c, None, None], diff) / nk[c]
            covs = floor_eigenvalues(covs.reshape(k * n_frames, d, d), self.reg_covar).reshape(k, n_frames, d, d)
            priors = nk / n
            logp = self._log_prob(local, means, covs, priors)
            norm = logsumexp(logp, axis=1)
            resp = np.exp(logp - norm[:, None])
            history.append(float(norm.mean()))
            self._iterated(len(history))
            if abs(history[-1] - ll) < self.tol:
                converged = True
                break
            ll = history[-1]
        return means, covs, priors, len(history), converged, history
