"""Ends that stay put: the learned trajectory starts and ends where the aligned demonstrations do.

GMR's last Gaussian regresses the final stretch with a slope; where the demonstrations
hold still at the end, that slope carries the output past the final pose (an overshoot of
several centimetres on real 7-D recordings, against under a millimetre for the plain mean
of the aligned pair). :func:`pin_ends` conditions the two ends instead: it adds to the GMR
output the correction that puts its first and last samples on the mean of the aligned
demonstrations' first and last samples, fading out with a minimum-jerk weight over
``fade`` of the trajectory at each end (so position, orientation and velocity stay
continuous, and the middle is GMR's). :func:`final_point_error` is the figure
``summary.json`` reports as ``arms.<arm>.final_point_error_m``.
"""

from __future__ import annotations

import numpy as np

from lfd import quaternion as quat
from lfd.geometry import min_jerk
from lfd.learning.poses import chordal_mean
from lfd.types import LearnedTrajectory, Selection

__all__ = ["FADE", "end_targets", "pin_ends", "final_point_error"]

#: share of the trajectory at each end over which the pinning correction fades out
FADE = 0.1


def _mean_pose(poses: np.ndarray) -> np.ndarray:
    """The mean (7,) of poses (k, 7): positions averaged, quaternions by their chordal mean, near the first."""
    top = chordal_mean([poses[:, 3:]])
    return np.concatenate([poses[:, :3].mean(axis=0), top if top @ poses[0, 3:] >= 0 else -top])


def end_targets(selection: Selection) -> tuple[np.ndarray, np.ndarray]:
    """The mean first and last poses (7,) of the aligned selected demonstrations."""
    aligned = np.asarray(selection.aligned)
    return _mean_pose(aligned[:, 0]), _mean_pose(aligned[:, -1])


def pin_ends(trajectory: LearnedTrajectory, selection: Selection, fade: float = FADE) -> LearnedTrajectory:
    """``trajectory`` with its ends on :func:`end_targets` (see the module docstring); covariances unchanged."""
    pose = np.array(trajectory.pose, float)
    m = len(pose)
    if m < 3:
        return trajectory
    start, end = end_targets(selection)
    u = np.linspace(0.0, 1.0, m)
    w_start = 1.0 - min_jerk(u / fade)  # 1 at the start, 0 beyond the fade
    w_end = min_jerk((u - (1.0 - fade)) / fade)  # 0 before the final fade, 1 at the end
    pose[:, :3] += w_start[:, None] * (start[:3] - pose[0, :3]) + w_end[:, None] * (end[:3] - pose[-1, :3])
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    for weight, target, at in ((w_start, start, 0), (w_end, end, -1)):
        dq = quat.multiply(target[3:], quat.conjugate(pose[at, 3:]))
        dq = dq if dq[3] >= 0 else -dq
        step = quat.normalize((1.0 - weight)[:, None] * identity + weight[:, None] * dq)
        pose[:, 3:] = quat.normalize(quat.multiply(step, pose[:, 3:]))
    return LearnedTrajectory(trajectory.t, pose, trajectory.covariance)


def final_point_error(trajectory: LearnedTrajectory, selection: Selection) -> float:
    """Distance (m) from the trajectory's last point to the mean of the aligned demonstrations' last points."""
    return float(np.linalg.norm(trajectory.pose[-1, :3] - end_targets(selection)[1][:3]))
