"""Poses as the learning steps need them, and the reproduction error of a learned trajectory."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from lfd import quaternion as quat
from lfd.checks import repaired
from lfd.types import Selection

__all__ = ["RENORMALISE_TOLERANCE", "chordal_mean", "max_steps", "prepare_poses", "reproduction_error"]

#: a quaternion whose norm is off 1 by more than this counts as renormalised (float noise does not)
RENORMALISE_TOLERANCE = 1e-6


def chordal_mean(series: Sequence[np.ndarray]) -> np.ndarray:
    """The chordal mean (4,) of unit quaternion series: the top eigenvector of ``sum_i mean_t q q^T``.

    It does not depend on the order of the series nor on the sign of any quaternion
    (``q q^T`` is the same for ``-q``); each series weighs the same, whatever its length.
    Its own sign is fixed by its largest component being positive.
    """
    scatter = sum(np.einsum("ti,tj->ij", q, q) / len(q) for q in series)
    _, vectors = np.linalg.eigh(np.asarray(scatter, float))
    top = vectors[:, -1]
    return top if top[np.argmax(np.abs(top))] > 0 else -top


def prepare_poses(poses: Sequence[np.ndarray], where: str = "poses", report: bool = True) -> list[np.ndarray]:
    """Make quaternions unit, sign-continuous in each series, and put all series in one hemisphere.

    ``q`` and ``-q`` are the same rotation, but not the same numbers: without
    this, DTW and the GMM would see jumps that no teacher made. The hemisphere
    is that of the series' :func:`chordal_mean`, which depends neither on the order
    of the recordings nor on the sign of any of their samples: the selection
    (eq. 1-2 on the components) is the same under any file order and under
    ``q -> -q`` of any recording or stretch of one. Every change is reported with
    :func:`lfd.checks.repaired` (``where`` names the data): ``quaternion_sign_flips``
    (samples whose sign was flipped) and ``quaternions_renormalised`` (samples whose
    norm was off 1 by more than :data:`RENORMALISE_TOLERANCE`).

    Parameters
    ----------
    poses : list of ndarray, shape (n_i, 7)
    where : str
        What the poses are, for the repair log (``"arm 'left'"``).

    Returns
    -------
    list of ndarray, shape (n_i, 7)
    """
    out = []
    flips = renormalised = 0
    raws = [np.asarray(pose[:, 3:], dtype=np.float64) for pose in poses]
    continuous = [quat.make_continuous(quat.normalize(raw)) for raw in raws]
    anchor = chordal_mean(continuous) if continuous else np.array([0.0, 0.0, 0.0, 1.0])
    for pose, raw, q in zip(poses, raws, continuous):
        renormalised += int(np.count_nonzero(np.abs(np.linalg.norm(raw, axis=1) - 1.0) > RENORMALISE_TOLERANCE))
        q = quat.to_hemisphere(q, anchor)
        flips += int(np.count_nonzero(np.einsum("ij,ij->i", q, raw) < 0))
        out.append(np.concatenate([pose[:, :3], q], axis=1))
    if report:  # (False: the same poses prepared again, whose repairs were reported once already)
        repaired("quaternion_sign_flips", flips, where)
        repaired("quaternions_renormalised", renormalised, where)
    return out


def reproduction_error(selection: Selection, trajectory_at: Callable[[np.ndarray], np.ndarray]) -> tuple[float, float]:
    """RMSE of the learned trajectory against the aligned demonstrations.

    Parameters
    ----------
    selection : Selection
        ``aligned`` (k, P, 7) on the time base ``t`` (P,).
    trajectory_at : callable
        Times (P,) -> learned poses (P, 7).

    Returns
    -------
    rmse_position_m : float
    rmse_orientation_deg : float
    """
    learned = trajectory_at(selection.t)  # (P, 7)
    demos = selection.aligned  # (k, P, 7)
    pos = np.sqrt(np.mean(np.sum((demos[:, :, :3] - learned[None, :, :3]) ** 2, axis=2)))
    ang = quat.angle_deg(demos[:, :, 3:], np.broadcast_to(learned[None, :, 3:], demos[:, :, 3:].shape))
    return float(pos), float(np.sqrt(np.mean(ang**2)))


def max_steps(pose: np.ndarray) -> tuple[float, float]:
    """The largest step between consecutive poses (n, 7): ``(max_step_m, max_angular_step_deg)``.

    ``summary.json`` reports them per arm for the learned trajectory (``arms.<arm>.max_step_m``,
    ``max_angular_step_deg``): a robot told to turn tens of degrees between two samples faults or whips.
    Zero for fewer than two poses.
    """
    pose = np.asarray(pose, dtype=np.float64)
    if len(pose) < 2:
        return 0.0, 0.0
    step = np.linalg.norm(np.diff(pose[:, :3], axis=0), axis=1)
    turn = quat.angle_deg(pose[1:, 3:], pose[:-1, 3:])
    return float(step.max()), float(turn.max())
