"""Poses as the learning steps need them, and the reproduction error of a learned trajectory."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from lfd import quaternion as quat
from lfd.types import Selection

__all__ = ["prepare_poses", "reproduction_error"]


def prepare_poses(poses: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Make quaternions sign-continuous in each series and put all series in one hemisphere.

    ``q`` and ``-q`` are the same rotation, but not the same numbers: without
    this, DTW and the GMM would see jumps that no teacher made. The hemisphere
    is that of the first series' first sample; the selected reference and its
    partner therefore share it too.

    Parameters
    ----------
    poses : list of ndarray, shape (n_i, 7)

    Returns
    -------
    list of ndarray, shape (n_i, 7)
    """
    out = []
    anchor = None
    for pose in poses:
        q = quat.make_continuous(quat.normalize(pose[:, 3:]))
        anchor = q[0] if anchor is None else anchor
        out.append(np.concatenate([pose[:, :3], quat.to_hemisphere(q, anchor)], axis=1))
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
