"""Gaussian mixture regression (paper eq. 4): the learned trajectory from a fitted mixture.

For a query ``t`` and each component ``k`` with blocks ``mu_k = (mu_k,t, mu_k,s)`` and
``Sigma_k = [[Sigma_k,t, Sigma_k,ts], [Sigma_k,st, Sigma_k,s]]``:

- responsibility ``alpha_k(t) = pi_k N(t | mu_k,t, Sigma_k,t) / sum_l pi_l N(t | mu_l,t, Sigma_l,t)``,
  computed in log space, so that it stays finite far from every component;
- conditional mean ``m_k(t) = mu_k,s + Sigma_k,st Sigma_k,t^-1 (t - mu_k,t)``;
- conditional covariance ``C_k = Sigma_k,s - Sigma_k,st Sigma_k,t^-1 Sigma_k,ts``.

The output is ``mean(t) = sum_k alpha_k m_k`` and, by the law of total covariance,
``cov(t) = sum_k alpha_k (C_k + m_k m_k^T) - mean mean^T``, evaluated as
``sum_k alpha_k (C_k + (m_k - mean)(m_k - mean)^T)`` (the same value, without cancellation).

The paper's eq. 4 writes ``alpha_k`` without the priors ``pi_k``; we include them, as in the
paper's source [19] (Calinon) and in every GMR implementation: without them a tiny
component would weigh as much as a large one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from lfd.errors import DataError
from lfd.maths.gaussian import log_gaussian, logsumexp
from lfd.types import POSE_DIMS, LearnedTrajectory, MixtureModel

QUATERNION_NORM_FLOOR = 1e-6
#: each component's time standard deviation is at least this share of the spacing of the components in time:
#: that of a uniform slice of it (1 / sqrt(12)), the width EM's time-sliced start gives every component
TIME_SD_FLOOR = 12**-0.5


def time_floored(model: MixtureModel, share: float = TIME_SD_FLOOR) -> MixtureModel:
    """``model`` with each component's time variance raised to ``(share * spacing)^2`` where it is below.

    ``spacing`` is the span of the components' mean times over ``K - 1``. GMR hands the output from
    one component to the next as fast as their time Gaussians allow, and follows each one's slope: a
    component far narrower in time than that spacing takes the output over within one or two
    samples and back. EM fits such components where the aligned demonstrations' common clock
    barely moves (a stretch that one of many demonstrations makes while the others wait: the mean
    clock advances by ``dt / k``) and where demonstrations recorded in different sessions form
    clusters of their own: with ``selector.k=all`` on real 7-D recordings the orientation then
    turned 18-50 degrees between two output samples. Raising ``Sigma_tt`` (a Gaussian convolved
    with time noise) keeps every component positive definite and lowers its slope
    ``Sigma_st / Sigma_tt``. The default share, a uniform slice's width, leaves the components of a
    smooth motion as EM fitted them (a turn through 200 degrees by 8 components keeps its 2-degree
    accuracy, ``tests/plugins/test_riemannian.py``) and raises the ones far narrower. A
    ``gmm=riemannian`` mixture is floored in its tangent covariances too.
    """
    means = np.asarray(model.means)
    k = len(means)
    if k < 2 or share <= 0:
        return model
    floor = (share * float(np.ptp(means[:, 0])) / (k - 1)) ** 2
    add = np.maximum(floor - model.covariances[:, 0, 0], 0.0)
    if not add.any():
        return model
    from lfd.maths.manifold import ManifoldMixture

    cov = np.array(model.covariances, dtype=np.float64)
    cov[:, 0, 0] += add
    if isinstance(model, ManifoldMixture):
        tangent = np.array(model.tangent_covariances, dtype=np.float64)
        tangent[:, 0, 0] += add
        return dataclasses.replace(model, covariances=cov, tangent_covariances=tangent)
    return dataclasses.replace(model, covariances=cov)


def _dims(name: str, dims: Sequence[int], n_dims: int) -> list[int]:
    dims = [int(d) for d in dims]
    if not dims or any(d < 0 or d >= n_dims for d in dims) or len(set(dims)) != len(dims):
        raise DataError(
            f"gmr: {name} must be distinct dimension indices of the mixture: expected values in [0, {n_dims - 1}], "
            f"received {dims}. Pass e.g. in_dims=(0,) for time as the input."
        )
    return dims


def gmr(
    model: MixtureModel, t: np.ndarray, in_dims: Sequence[int] = (0,), out_dims: Sequence[int] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Condition the mixture on its input dimensions at every query point.

    Parameters
    ----------
    model : MixtureModel
        ``K`` components in ``D`` dimensions.
    t : ndarray, shape (m,) or (m, d_in)
        Query points (times); shape (m,) when there is one input dimension.
    in_dims : sequence of int
        The input dimensions (default: column 0, time).
    out_dims : sequence of int, optional
        The output dimensions; default: every dimension not in ``in_dims``, in order.

    Returns
    -------
    mean : ndarray, shape (m, d_out)
    cov : ndarray, shape (m, d_out, d_out)
    """
    n_dims = model.means.shape[1]
    ins = _dims("in_dims", in_dims, n_dims)
    outs = _dims("out_dims", [d for d in range(n_dims) if d not in ins] if out_dims is None else out_dims, n_dims)
    if set(ins) & set(outs):
        raise DataError(
            f"gmr: in_dims {ins} and out_dims {outs} overlap: expected disjoint sets of dimensions. "
            "Remove the shared dimensions from out_dims."
        )
    q = np.asarray(t, dtype=np.float64)
    q = q[:, None] if q.ndim == 1 and len(ins) == 1 else q
    if q.ndim != 2 or q.shape[1] != len(ins) or not np.isfinite(q).all():
        raise DataError(
            f"gmr: the query points must be a finite array of shape (m,) or (m, {len(ins)}) for in_dims {ins}, "
            f"received shape {np.shape(t)}{'' if np.isfinite(q).all() else ' with NaN or inf'}. "
            "Pass the query times as a 1-D array of finite numbers."
        )
    mu_i, mu_o = model.means[:, ins], model.means[:, outs]  # (K, d_in), (K, d_out)
    s_ii = model.covariances[:, ins][:, :, ins]  # (K, d_in, d_in)
    s_oi = model.covariances[:, outs][:, :, ins]  # (K, d_out, d_in)
    s_oo = model.covariances[:, outs][:, :, outs]  # (K, d_out, d_out)
    gain = np.linalg.solve(s_ii, np.swapaxes(s_oi, -1, -2)).swapaxes(-1, -2)  # Sigma_st Sigma_t^-1, (K, d_out, d_in)
    cond_cov = s_oo - gain @ np.swapaxes(s_oi, -1, -2)  # (K, d_out, d_out)

    with np.errstate(divide="ignore"):
        log_w = log_gaussian(q, mu_i, s_ii, "gmr") + np.log(model.priors)[None, :]  # (m, K)
    alpha = np.exp(log_w - logsumexp(log_w, axis=1)[:, None])  # (m, K), rows sum to 1

    # conditional means of every component at every query point, (K, m, d_out)
    cond_means = mu_o[:, None, :] + np.einsum("koi,kmi->kmo", gain, q[None, :, :] - mu_i[:, None, :])
    mean = np.einsum("mk,kmo->mo", alpha, cond_means)
    cov = np.einsum("mk,kop->mop", alpha, cond_cov)
    for k in range(model.n_components):  # one (m, d_out, d_out) term per component keeps memory at O(m d^2)
        dev = cond_means[k] - mean
        cov += alpha[:, k, None, None] * dev[:, :, None] * dev[:, None, :]
    return mean, cov


def learned_trajectory(model: MixtureModel, t: np.ndarray, time_floor: float = TIME_SD_FLOOR) -> LearnedTrajectory:
    """The learned pose trajectory: GMR of ``[x, y, z, qx, qy, qz, qw]`` on time.

    The regressed quaternion ``q`` is normalised to unit length. Its covariance is
    propagated through the normalisation to first order: with ``J = (I - u u^T) / |q|``
    and ``u = q / |q|``, the quaternion block becomes ``J C_qq J^T`` and the
    position-quaternion block ``C_pq J^T``. The quaternion block thus lies in the
    tangent space of the unit sphere at ``u`` (rank 3, zero variance along ``u``),
    as a distribution of unit quaternions must. The components' time variances are
    floored first (:func:`time_floored` with ``share=time_floor``; 0 leaves them as fitted),
    so that no component takes the output over between two samples.

    Parameters
    ----------
    model : MixtureModel
        Over ``[t, x, y, z, qx, qy, qz, qw]`` (D = 8).
    t : ndarray, shape (m,)
        Query times, seconds.
    time_floor : float
        The share of the components' spacing in time below which no component's time standard
        deviation goes (:data:`TIME_SD_FLOOR`); 0: the mixture as EM fitted it (paper eq. 4).

    Returns
    -------
    LearnedTrajectory
        ``pose`` (m, 7) with unit quaternions, ``covariance`` (m, 7, 7).
    """
    n_dims = model.means.shape[1]
    if n_dims != 1 + len(POSE_DIMS):
        raise DataError(
            f"learned_trajectory needs a mixture over [t, x, y, z, qx, qy, qz, qw]: expected D = 8, "
            f"received D = {n_dims}. Fit the GMM on np.column_stack([t, pose]), or call gmr() for other data."
        )
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1:
        raise DataError(
            f"learned_trajectory expects the query times as a 1-D array (m,), received shape {t.shape}. "
            "Pass e.g. np.linspace(t0, t1, m)."
        )
    from lfd.maths.manifold import ManifoldMixture, on_manifold
    from lfd.maths.tp import FramedMixture, framed_trajectory

    if isinstance(model, FramedMixture):  # gmm=tpgmm: GMR in each frame, then their product
        return framed_trajectory(model, t, time_floor=time_floor)
    model = time_floored(model, time_floor)
    if isinstance(model, ManifoldMixture):  # gmm=riemannian: GMR on R^3 x S^3
        return on_manifold(model, t)
    mean, cov = gmr(model, t)
    return normalised(t, mean, cov)


def normalised(t: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> LearnedTrajectory:
    """The trajectory of a regressed pose Gaussian, ``mean`` (m, 7) and ``cov`` (m, 7, 7) at times ``t`` (m,):
    unit quaternions, their covariance propagated through the normalisation (see :func:`learned_trajectory`)."""
    norm = np.linalg.norm(mean[:, 3:], axis=1)
    if (norm < QUATERNION_NORM_FLOOR).any():
        row = int(np.argmax(norm < QUATERNION_NORM_FLOOR))
        raise DataError(
            f"learned_trajectory: the regressed quaternion at t = {t[row]:.6g} s has norm {norm[row]:.3g}: expected "
            "a clearly non-zero quaternion, received one near zero, which happens when the demonstrations mix q and "
            "-q. Make the quaternions of all demonstrations continuous and in one hemisphere "
            "(lfd.quaternion.make_continuous, to_hemisphere) before fitting."
        )
    unit = mean[:, 3:] / norm[:, None]
    jac = (np.eye(4)[None] - unit[:, :, None] * unit[:, None, :]) / norm[:, None, None]  # (m, 4, 4)
    full = np.zeros_like(cov)  # (m, 7, 7): block-diagonal [I_3, J] applied on both sides
    full[:, :3, :3] = np.eye(3)
    full[:, 3:, 3:] = jac
    cov = full @ cov @ np.swapaxes(full, -1, -2)
    pose = np.concatenate([mean[:, :3], unit], axis=1)
    return LearnedTrajectory(t, pose, 0.5 * (cov + np.swapaxes(cov, -1, -2)))
