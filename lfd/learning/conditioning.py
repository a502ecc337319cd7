"""A learned trajectory reproduced from a given start, bent as the demonstrations' spread says.

The learned trajectory ``mu(t)`` (the GMR output of any GMM backend) is the mean of a Gaussian over
whole trajectories. Its covariance comes from the aligned demonstrations (ProMP-like): each
demonstration's deviation from ``mu`` in the tangent space of the pose manifold, ``d_i(t) = (p_i - mu_p,
log(mu_q^-1 q_i))`` (6-D: metres, radians, the log map at the mean), and the cross-covariance of the
deviations at ``t`` with those at the start, ``C(t) = cov(d(t), d(0))`` (6 x 6), estimated from the
centred deviations. A smooth prior (a squared-exponential kernel in phase ``u``, isotropic variance
``S`` per block) is added so that the start is reached in every direction, also those in which the
demonstrations never varied, and so that a few demonstrations do not over-fit the cross-covariance.
Conditioning on ``d(0) = start - mu(0)`` gives the deviation

    delta(t) = (C(t) + k(u) S) (C(0) + S)^-1 d(0),     k(u) = exp(-u^2 / (2 l^2)),

where the prior's strength (``S`` over the start's variance) and fade ``l`` are chosen among
:data:`STRENGTHS` x :data:`FADES` by leave-one-out over the demonstrations (each predicted from its
own start and the others): a very strong prior is a shift of the start's offset that fades out.

and the pose ``(mu_p + delta_p, mu_q exp(delta_q))`` (unit quaternions). ``delta(0) = d(0)``: the
reproduction starts exactly at ``start``. A demonstration that started further to the left and went
elsewhere makes the conditioned path go there too (not a plain shift of the mean).

With fewer demonstrations than the start's varying dimensions plus one, the start's covariance is
singular in some direction and the conditioning extrapolates (3 demonstrations of a 7-D motion):
the unconditioned trajectory is returned, and ``note`` says why; also where no prior predicts the
demonstrations from their starts better than the unconditioned trajectory does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.maths.manifold import quat_exp, quat_log
from lfd.types import ArmResult

__all__ = [
    "Conditioned",
    "condition_on_start",
    "to_tangent",
    "from_tangent",
    "resampled",
    "varying_dims",
    "choose_prior",
    "align_to_trajectory",
]

#: the prior's unit variance, as a share of the demonstrations' mean variance at the start (per block)
PRIOR_SHARE = 1.0
#: the prior's strengths and fade shares tried, the one that predicts the demonstrations best kept (choose_prior)
STRENGTHS = (0.03, 0.3, 3.0, 1e3)
FADES = (0.05, 0.15, 0.4)
#: a coordinate of the start's deviation varies when its standard deviation exceeds this (m, then rad)
VARYING_SD = (1e-4, 1e-4)
POSITION_FLOOR = 1e-4  # m: the prior's smallest standard deviation (planar data: z never varies)
ROTATION_FLOOR = 1e-3  # rad


@dataclass(frozen=True)
class Conditioned:
    """A reproduction from a given start.

    Attributes
    ----------
    pose : ndarray, shape (n, 7)
        x, y, z, qx, qy, qz, qw (unit quaternions) on the learned trajectory's time base.
    note : str or None
        Why the conditioning fell back to the unconditioned trajectory; None when it conditioned.
    """

    pose: np.ndarray
    note: str | None = None


def to_tangent(base: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Deviations (..., n, 6) of ``poses`` (..., n, 7) from ``base`` (n, 7): position difference, log map at base."""
    rel = quat.multiply(quat.conjugate(base[..., 3:]), poses[..., 3:])
    return np.concatenate([poses[..., :3] - base[..., :3], quat_log(rel)], axis=-1)


def from_tangent(base: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Poses (n, 7) reached from ``base`` (n, 7) along deviations ``delta`` (n, 6); unit quaternions."""
    q = quat.normalize(quat.multiply(base[:, 3:], quat_exp(delta[:, 3:])))
    return np.concatenate([base[:, :3] + delta[:, :3], q], axis=1)


def resampled(pose: np.ndarray, n: int) -> np.ndarray:
    """``pose`` (m, 7) at ``n`` points of equal phase (linear; quaternions renormalised), (n, 7)."""
    pose = np.asarray(pose, dtype=np.float64)
    if len(pose) == n:
        return pose
    u, v = np.linspace(0.0, 1.0, len(pose)), np.linspace(0.0, 1.0, n)
    out = np.column_stack([np.interp(v, u, pose[:, d]) for d in range(7)])
    out[:, 3:] = quat.normalize(out[:, 3:])
    return out


def varying_dims(deviations: np.ndarray) -> int:
    """How many of the 6 tangent coordinates of the start's deviations (N, 6) vary across demonstrations."""
    sd = deviations.std(axis=0)
    return int(np.count_nonzero(sd[:3] > VARYING_SD[0]) + np.count_nonzero(sd[3:] > VARYING_SD[1]))


def _demonstrations(result: ArmResult, aligned: Sequence[np.ndarray] | None, n: int) -> np.ndarray:
    """The aligned demonstrations on the trajectory's ``n`` samples, (N, n, 7), in the mean's hemisphere."""
    demos = list(result.selection.aligned) if aligned is None else list(aligned)
    out = []
    for i, demo in enumerate(demos):
        demo = np.asarray(demo, dtype=np.float64)
        if demo.ndim != 2 or demo.shape[1] != 7 or len(demo) < 2 or not np.isfinite(demo).all():
            raise DataError(
                f"condition_on_start: aligned demonstration {i} must be a finite (n, 7) array of poses with n >= 2 "
                f"(x, y, z, qx, qy, qz, qw), received shape {demo.shape}. Pass the demonstrations aligned to the "
                "learned trajectory (e.g. result.selection.aligned), or None to use those the result holds."
            )
        out.append(resampled(demo, n))
    return np.asarray(out).reshape(len(out), n, 7)


def _check_start(start: np.ndarray) -> np.ndarray:
    s = np.asarray(start, dtype=np.float64)
    if s.shape != (7,) or not np.isfinite(s).all() or np.linalg.norm(s[3:]) < 1e-6:
        raise DataError(
            f"condition_on_start: the start must be one finite pose of shape (7,) (x, y, z, qx, qy, qz, qw, a "
            f"non-zero quaternion), received shape {s.shape}. Pass e.g. the robot's current pose, "
            "np.array([x, y, z, qx, qy, qz, qw])."
        )
    return np.concatenate([s[:3], s[3:] / np.linalg.norm(s[3:])])


def condition_on_start(result: ArmResult, aligned: Sequence[np.ndarray] | None, start: np.ndarray) -> Conditioned:
    """The arm's learned trajectory reproduced from ``start``, for every GMM backend.

    Parameters
    ----------
    result : ArmResult
        The arm's learning: its ``trajectory`` (n points) is the mean.
    aligned : sequence of ndarray, shape (n_i, 7), or None
        The demonstrations aligned to the trajectory (each resampled to its n points by phase);
        None: those the result holds (``result.selection.aligned``, the selected ones).
    start : ndarray, shape (7,)
        The pose to start from (x, y, z, qx, qy, qz, qw).

    Returns
    -------
    Conditioned
        ``pose`` (n, 7) starting at ``start``, or the unconditioned trajectory with a ``note`` saying why.
    """
    start = _check_start(start)
    mean = np.asarray(result.trajectory.pose, dtype=np.float64)
    t = np.asarray(result.trajectory.t, dtype=np.float64)
    demos = _demonstrations(result, aligned, len(mean))
    dev = to_tangent(mean, demos)  # (N, n, 6)
    n_demos = len(dev)
    dims = varying_dims(dev[:, 0]) if n_demos else 0
    if n_demos < dims + 1 or n_demos < 2:
        return Conditioned(
            mean.copy(),
            f"not conditioned on the start: {n_demos} demonstration(s) for a start that varies in {dims} "
            f"dimension(s); conditioning needs at least {max(dims + 1, 2)} (fewer make the start's covariance "
            "singular and the path extrapolate). Reproduced the learned trajectory; give more demonstrations "
            "(e.g. selector.k=all) to condition.",
        )
    d0 = to_tangent(mean[:1], start[None, None, :])[0, 0]  # (6,)
    span = max(float(t[-1] - t[0]), 1e-9)
    choice = choose_prior(dev, (t - t[0]) / span)
    if choice is None:
        return Conditioned(
            mean.copy(),
            f"not conditioned on the start: conditioned on each of the {n_demos} demonstrations' starts from the "
            "others, the reproduction was further from that demonstration than the learned trajectory is. "
            "Reproduced the learned trajectory; more demonstrations that vary as the new start does would help.",
        )
    return Conditioned(from_tangent(mean, _deviation(dev, (t - t[0]) / span, d0, *choice)), None)


def _deviation(dev: np.ndarray, u: np.ndarray, d0: np.ndarray, strength: float, fade_share: float) -> np.ndarray:
    """The conditioned deviation (n, 6) from the demonstrations' deviations ``dev`` (N, n, 6) at phase ``u`` (n,)."""
    centred = dev - dev.mean(axis=0)
    cross = np.einsum("itj,ik->tjk", centred, centred[:, 0]) / (len(dev) - 1)  # (n, 6, 6): cov(d(t), d(0))
    prior = strength * _prior(cross[0])
    fade = np.exp(-0.5 * (u / fade_share) ** 2)  # (n,)
    gain = np.linalg.solve(cross[0] + prior, d0)  # (6,)
    return np.einsum("tjk,k->tj", cross, gain) + fade[:, None] * (prior @ gain)[None, :]


def choose_prior(dev: np.ndarray, u: np.ndarray) -> tuple[float, float] | None:
    """The prior (strength, fade share) that best predicts each demonstration from its start and the others.

    Leave-one-out over the demonstrations' deviations ``dev`` (N, n, 6) at phase ``u`` (n,), each block's
    error scaled by its variance; None where no candidate beats the unconditioned mean (zero deviation).
    """
    scale = 1.0 / np.maximum(np.concatenate([np.full(3, dev[..., :3].var()), np.full(3, dev[..., 3:].var())]), 1e-12)
    best, best_err = None, float(np.mean([np.mean(d**2 @ scale) for d in dev]))
    for strength in STRENGTHS:
        for fade_share in FADES:
            err = 0.0
            for i in range(len(dev)):
                rest = np.delete(dev, i, axis=0)
                err += float(np.mean((_deviation(rest, u, dev[i, 0], strength, fade_share) - dev[i]) ** 2 @ scale))
            if err / len(dev) < best_err:
                best, best_err = (strength, fade_share), err / len(dev)
    return best


def _prior(c00: np.ndarray) -> np.ndarray:
    """The smooth prior's variance S (6, 6): a share of the start's mean variance per block, with a floor."""
    pos = max(PRIOR_SHARE * float(np.trace(c00[:3, :3])) / 3.0, POSITION_FLOOR**2)
    rot = max(PRIOR_SHARE * float(np.trace(c00[3:, 3:])) / 3.0, ROTATION_FLOOR**2)
    return np.diag([pos, pos, pos, rot, rot, rot])


def align_to_trajectory(result: ArmResult, poses: Sequence[np.ndarray], dtw: object) -> list[np.ndarray]:
    """Each demonstration (n_i, 7) warped onto the learned trajectory's samples by ``dtw.path``, (n, 7) each.

    Every trajectory sample gets the mean of the demonstration's samples that the warping path matches to
    it (quaternions renormalised); the path starts at both starts, so each keeps its own start. Use it to
    condition on every training demonstration where the selection kept only a few (``selector.k=2``).
    """
    mean = np.asarray(result.trajectory.pose, dtype=np.float64)
    out = []
    for demo in poses:
        demo = np.asarray(demo, dtype=np.float64)
        path = np.asarray(dtw.path(mean, demo))  # type: ignore[attr-defined]
        sums = np.zeros_like(mean)
        np.add.at(sums, path[:, 0], demo[path[:, 1]])
        warped = sums / np.bincount(path[:, 0], minlength=len(mean))[:, None]
        warped[:, 3:] = quat.normalize(warped[:, 3:])
        out.append(warped)
    return out
