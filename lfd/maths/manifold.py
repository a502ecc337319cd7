"""Gaussians on R^4 x S^3 ([t, position] x unit quaternion) and their regression (``gmm=riemannian``).

A point is ``[t, x, y, z, qx, qy, qz, qw]``. Its tangent space at a point ``m`` is R^7:
``log_m(p) = [t - m_t, pos - m_pos, Log(m_q^* p_q)]`` where ``Log`` of a unit quaternion is its
rotation vector (angle times axis, in the frame of ``m_q``); ``exp_m`` undoes it. The rotation
vector of the shorter of ``r`` and ``-r`` is taken, so that ``q`` and ``-q`` are the same point
and every orientation lies within 180 degrees of every mean. This is the representation of
pbdlib and riepybdlib (Calinon, "Gaussians on Riemannian manifolds", 2020), with the left-
trivialised frame of SO(3): a tangent vector at ``a`` moves to ``b``'s frame by the rotation
``b^* a`` (:func:`transport`).

:class:`ManifoldMixture` is a :class:`MixtureModel` whose components are centred on the
manifold (unit quaternions in the means) with covariances in their tangent spaces
(``tangent_covariances``, (K, 7, 7)); ``covariances`` holds the same in the 8-D embedding
(quaternion block ``B Sigma B^T`` plus a tiny variance along the mean quaternion), so that the
library, figures and corrections that read the embedding keep working. :func:`manifold_gmr` is
GMR on the manifold: the output is found by Gauss-Newton steps in the tangent space of the
current estimate, each component's conditional mean transported there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lfd import quaternion as quat
from lfd.maths.gaussian import log_gaussian, logsumexp
from lfd.types import LearnedTrajectory, MixtureModel

__all__ = [
    "quat_log",
    "quat_exp",
    "log_map",
    "exp_map",
    "transport",
    "embedding",
    "ManifoldMixture",
    "manifold_gmr",
    "on_manifold",
]

NORMAL_VARIANCE = 1e-12  # the embedding's variance along the mean quaternion (off the sphere)
GMR_ITERATIONS = 10


def quat_log(r: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of unit quaternions ``r`` (..., 4), of the shorter of ``r`` and ``-r``."""
    r = np.where(r[..., 3:4] < 0.0, -r, r)
    v = r[..., :3]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, r[..., 3:4])
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 2.0)  # small angles: 2 v
    return v * scale


def quat_exp(v: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation vectors ``v`` (..., 3)."""
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    scale = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-300), 0.5)
    return np.concatenate([v * scale, np.cos(half)], axis=-1)


def log_map(base: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Tangent vectors (..., 7) at ``base`` (..., 8) of ``points`` (..., 8)."""
    rel = quat.multiply(quat.conjugate(base[..., 4:]), points[..., 4:])
    return np.concatenate([points[..., :4] - base[..., :4], quat_log(rel)], axis=-1)


def exp_map(base: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points (..., 8) reached from ``base`` (..., 8) along tangent vectors ``u`` (..., 7)."""
    q = quat.multiply(base[..., 4:], quat_exp(u[..., 4:]))
    return np.concatenate([base[..., :4] + u[..., :4], q], axis=-1)


def transport(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) taking rotation vectors in ``q_from``'s frame to ``q_to``'s."""
    rel = quat.multiply(quat.conjugate(q_to), q_from)
    rows = quat.rotate(rel[..., None, :], np.eye(3))  # (..., 3, 3): row i is R e_i
    return np.swapaxes(rows, -1, -2)


def quaternion_jacobian(q: np.ndarray) -> np.ndarray:
    """``B`` (..., 4, 3): the change of ``q`` (..., 4) per rotation vector in its own frame (``q * [v/2, 0]``)."""
    eye = np.eye(3)
    cols = [0.5 * quat.multiply(q, np.concatenate([eye[i], [0.0]])) for i in range(3)]
    return np.stack(cols, axis=-1)


def embedding(means: np.ndarray, tangent_covariances: np.ndarray) -> np.ndarray:
    """Covariances (K, 8, 8) in ``[t, pos, q]`` of tangent covariances (K, 7, 7) at ``means`` (K, 8)."""
    k = len(means)
    lift = np.zeros((k, 8, 7))
    lift[:, :4, :4] = np.eye(4)
    lift[:, 4:, 4:] = quaternion_jacobian(means[:, 4:])
    cov = lift @ tangent_covariances @ np.swapaxes(lift, -1, -2)
    normal = means[:, 4:]
    cov[:, 4:, 4:] += NORMAL_VARIANCE * normal[:, :, None] * normal[:, None, :]
    return 0.5 * (cov + np.swapaxes(cov, -1, -2))


@dataclass(frozen=True)
class ManifoldMixture(MixtureModel):
    """A mixture on R^4 x S^3: ``means`` (K, 8) with unit quaternions, ``tangent_covariances`` (K, 7, 7)."""

    tangent_covariances: np.ndarray = field(default_factory=lambda: np.zeros((0, 7, 7)))

    @classmethod
    def from_tangent(cls, priors: np.ndarray, means: np.ndarray, tangent_covariances: np.ndarray) -> ManifoldMixture:
        return cls(priors, means, embedding(means, tangent_covariances), tangent_covariances)


def manifold_gmr(model: ManifoldMixture, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """GMR of ``[pos, q]`` on time over the manifold.

    Parameters
    ----------
    model : ManifoldMixture
    t : ndarray, shape (m,)

    Returns
    -------
    pose : ndarray, shape (m, 7)
        Positions and unit quaternions.
    tangent_cov : ndarray, shape (m, 6, 6)
        The output's covariance in its own tangent space (position, rotation vector).
    """
    mu, sig = model.means, model.tangent_covariances  # (K, 8), (K, 7, 7)
    s_tt = sig[:, :1, :1]
    gain = sig[:, 1:, :1] / s_tt  # (K, 6, 1)
    cond = sig[:, 1:, 1:] - gain @ sig[:, :1, 1:]  # (K, 6, 6)
    with np.errstate(divide="ignore"):
        log_w = log_gaussian(t[:, None], mu[:, :1], s_tt, "gmr") + np.log(model.priors)[None, :]
    alpha = np.exp(log_w - logsumexp(log_w, axis=1)[:, None])  # (m, K)
    # each component's conditional mean in its own tangent space, (m, K, 6), then as a point on the manifold
    shift = (t[:, None] - mu[None, :, 0])[:, :, None] * gain[None, :, :, 0]
    lead = shift.shape[:2]
    targets = exp_map(np.broadcast_to(mu, (*lead, 8)), np.concatenate([np.zeros((*lead, 1)), shift], axis=-1))
    estimate = targets[np.arange(len(t)), np.argmax(alpha, axis=1)]  # (m, 8): the heaviest component's
    for _ in range(GMR_ITERATIONS):
        u = log_map(estimate[:, None, :], targets)[:, :, 1:]  # (m, K, 6)
        step = np.einsum("mk,mkd->md", alpha, u)
        estimate = exp_map(estimate, np.concatenate([np.zeros((len(t), 1)), step], axis=1))
        if np.abs(step).max() < 1e-10:
            break
    u = log_map(estimate[:, None, :], targets)[:, :, 1:]
    rot = np.zeros((len(t), mu.shape[0], 6, 6))
    rot[:, :, :3, :3] = np.eye(3)
    rot[:, :, 3:, 3:] = transport(mu[None, :, 4:], estimate[:, None, 4:])
    cov = np.einsum("mk,mkab->mab", alpha, rot @ cond[None] @ np.swapaxes(rot, -1, -2))
    mean_u = np.einsum("mk,mka->ma", alpha, u)  # ~0 at convergence
    cov += np.einsum("mk,mka,mkb->mab", alpha, u, u) - mean_u[:, :, None] * mean_u[:, None, :]
    return estimate[:, 1:], 0.5 * (cov + np.swapaxes(cov, -1, -2))


def on_manifold(model: ManifoldMixture, t: np.ndarray) -> LearnedTrajectory:
    """The learned trajectory of a :class:`ManifoldMixture` at times ``t`` (m,).

    The covariance (m, 7, 7) is the tangent one carried into ``[x, y, z, qx, qy, qz, qw]`` by the
    quaternion's Jacobian, so that it has the layout (and the rank-3 quaternion block) of the
    Euclidean backends' output.
    """
    pose, tangent = manifold_gmr(model, t)
    lift = np.zeros((len(t), 7, 6))
    lift[:, :3, :3] = np.eye(3)
    lift[:, 3:, 3:] = quaternion_jacobian(pose[:, 3:])
    cov = lift @ tangent @ np.swapaxes(lift, -1, -2)
    return LearnedTrajectory(t, pose, 0.5 * (cov + np.swapaxes(cov, -1, -2)))
