"""Task-parameterised GMR (Calinon's TP-GMM, as pbdlib's time-driven TP-GMR), in numpy.

A :class:`FramedMixture` holds, per component ``k`` and frame ``j``, a Gaussian ``(mu_kj, Sigma_kj)``
over ``[t, pose]`` seen from frame ``j``. A frame ``(p, q)`` maps a sample seen from it to the world by
``x = A x_local + b`` with ``A = diag(1, R(q), L(q))``, ``b = (0, p, 0)`` and ``L(q)`` the matrix of
``r -> q * r`` (:func:`affine`): exact for positions, and for quaternions as 4-vectors (``A`` is
orthogonal; a Gaussian over quaternions as 4-vectors is the stated approximation, renormalised after).

:func:`framed_trajectory` regresses each frame's mixture on time (GMR, :func:`lfd.maths.gmr.gmr`), maps
each frame's output Gaussian ``N(m_j(t), C_j(t))`` to the world with that frame's pose, and multiplies
them: ``C(t) = (sum_j C_j'^-1)^-1``, ``m(t) = C(t) sum_j C_j'^-1 m_j'``. The product is taken after the
regression on time, as pbdlib does, not of the components' joint Gaussians: frames that disagree
would otherwise move the components along time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from lfd import quaternion as quat
from lfd.types import LearnedTrajectory, MixtureModel

__all__ = [
    "FramedMixture",
    "affine",
    "frame_disagreement",
    "frame_gaussians",
    "framed_trajectory",
    "product_trajectory",
]

_FLIP = np.diag([1.0, 1, 1, -1, -1, -1, -1])  # q -> -q on a pose Gaussian


@dataclass(frozen=True)
class FramedMixture(MixtureModel):
    """A TP-GMM. The base fields (D = 8) are its ``world`` frame's mixture (a plain GMM of the same data).

    Attributes
    ----------
    frame_means : ndarray, shape (K, F, 8)
    frame_covariances : ndarray, shape (K, F, 8, 8)
    frame_names : tuple of str, length F
        ``("start", "world", "left_pick_1", "left_place_1", ...)``: the task's object labels after the two.
    reference_frames : ndarray, shape (F, 7)
        The frames of the first aligned demonstration (the reference): its learned trajectory's.
    """

    frame_means: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 8)))
    frame_covariances: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 8, 8)))
    frame_names: tuple[str, ...] = ()
    reference_frames: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))

    def frame(self, j: int) -> MixtureModel:
        """Frame ``j``'s mixture (K components over ``[t, pose]`` as seen from it)."""
        return MixtureModel(self.priors, self.frame_means[:, j], self.frame_covariances[:, j])


def _left_matrix(q: np.ndarray) -> np.ndarray:
    """(4, 4) matrix of ``r -> q * r`` (scalar-last quaternions)."""
    return np.stack([quat.multiply(q, e) for e in np.eye(4)], axis=1)


def affine(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The maps of frames (..., 7) on ``[t, pose]`` samples: ``A`` (..., 8, 8) orthogonal and ``b`` (..., 8)."""
    frames = np.asarray(frames, dtype=np.float64)
    lead = frames.shape[:-1]
    flat = frames.reshape(-1, 7)
    A = np.zeros((len(flat), 8, 8))
    A[:, 0, 0] = 1.0
    q = quat.normalize(flat[:, 3:])
    A[:, 1:4, 1:4] = np.stack([quat.rotate(qi, np.eye(3)).T for qi in q])  # columns: R e_i
    A[:, 4:, 4:] = np.stack([_left_matrix(qi) for qi in q])
    b = np.zeros((len(flat), 8))
    b[:, 1:4] = flat[:, :3]
    return A.reshape(*lead, 8, 8), b.reshape(*lead, 8)


def frame_gaussians(
    model: FramedMixture, t: np.ndarray, frames: np.ndarray | None = None, time_floor: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Each frame's GMR on times ``t`` (m,) mapped to the world: means (F, m, 7) and covariances (F, m, 7, 7).

    ``frames`` (F, 7) None: the reference demonstration's. The quaternions are put in the first frame's
    hemisphere (q and -q are one rotation), so that the Gaussians can be multiplied or compared.
    """
    from lfd.maths.gmr import TIME_SD_FLOOR, gmr, time_floored

    t = np.asarray(t, dtype=np.float64)
    A, b = affine(model.reference_frames if frames is None else frames)  # (F, 8, 8), (F, 8)
    share = TIME_SD_FLOOR if time_floor is None else time_floor
    means: list[np.ndarray] = []
    covs: list[np.ndarray] = []
    for j in range(len(model.frame_names)):
        mean, cov = gmr(time_floored(model.frame(j), share), t)  # (m, 7), (m, 7, 7) seen from frame j
        a = A[j, 1:, 1:]
        mean, cov = mean @ a.T + b[j, 1:], a @ cov @ a.T
        if means:
            flip = np.einsum("mi,mi->m", mean[:, 3:], means[0][:, 3:]) < 0
            mean = np.where(flip[:, None], mean @ _FLIP, mean)
            cov = np.where(flip[:, None, None], _FLIP @ cov @ _FLIP, cov)
        means.append(mean)
        covs.append(0.5 * (cov + np.swapaxes(cov, -1, -2)))
    return np.asarray(means), np.asarray(covs)


def frame_disagreement(means: np.ndarray, covs: np.ndarray, product: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How little the frames support their product, per sample.

    Where a frame is confident (small spread) and the others are not, the product follows it: it lies
    within a few of that frame's standard deviations. Where confident frames predict places far apart,
    the product lies between them, where no frame put it.

    Parameters
    ----------
    means : ndarray, shape (F, m, 7)
    covs : ndarray, shape (F, m, 7, 7)
        :func:`frame_gaussians`' output.
    product : ndarray, shape (m, 7)
        The product's poses (:func:`product_trajectory`).

    Returns
    -------
    sd : ndarray, shape (m,)
        The product's position from the nearest frame's prediction, in that frame's standard deviations
        (Mahalanobis on the positions).
    metres : ndarray, shape (m,)
        The largest distance between two frames' predicted positions.
    """
    d = product[None, :, :3] - means[:, :, :3]  # (F, m, 3)
    sd = np.sqrt(np.einsum("fmi,fmi->fm", d, np.linalg.solve(covs[:, :, :3, :3], d[..., None])[..., 0]))
    metres = np.zeros(means.shape[1])
    for i, j in combinations(range(len(means)), 2):
        metres = np.maximum(metres, np.linalg.norm(means[i, :, :3] - means[j, :, :3], axis=1))
    return sd.min(axis=0), metres


def product_trajectory(t: np.ndarray, means: np.ndarray, covs: np.ndarray) -> LearnedTrajectory:
    """The product of the frames' Gaussians (F, m, 7) and (F, m, 7, 7) on times ``t`` (m,): unit quaternions."""
    from lfd.maths.gmr import normalised

    prec = np.linalg.inv(covs)  # (F, m, 7, 7)
    cov = np.linalg.inv(prec.sum(axis=0))
    info = np.einsum("fmij,fmj->mi", prec, means)
    return normalised(np.asarray(t, dtype=np.float64), np.einsum("mij,mj->mi", cov, info), cov)


def framed_trajectory(
    model: FramedMixture, t: np.ndarray, frames: np.ndarray | None = None, time_floor: float | None = None
) -> LearnedTrajectory:
    """The TP-GMR trajectory on times ``t`` (m,) in the scene whose frames are ``frames`` (F, 7).

    ``frames`` None: the reference demonstration's. ``time_floor``: as :func:`lfd.maths.gmr.learned_trajectory`
    (None: its default), applied to each frame's mixture. Quaternions are unit; the covariance is the
    product's, propagated through the normalisation as there.
    """
    t = np.asarray(t, dtype=np.float64)
    return product_trajectory(t, *frame_gaussians(model, t, frames, time_floor))
