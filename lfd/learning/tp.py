"""Task-parameterised mixtures (Calinon's TP-GMM, as pbdlib): the product of the frames' Gaussians in a new scene.

A :class:`FramedMixture` holds, per component ``k`` and frame ``j``, a Gaussian ``(mu_kj, Sigma_kj)`` over
``[t, pose]`` seen from frame ``j`` (:mod:`lfd.learning.frames`). In a scene whose frames map by
``(A_j, b_j)``, each becomes ``N(A_j mu_kj + b_j, A_j Sigma_kj A_j^T)`` in the world, and the component is
their product: ``Sigma_k = (sum_j Sigma_kj'^-1)^-1``, ``mu_k = Sigma_k sum_j Sigma_kj'^-1 mu_kj'``. GMR on
time of the product mixture gives the trajectory; the action points are then pinned to the objects
(:func:`lfd.learning.frames.pinned`), so that every grasp and release sits where its object is.

:func:`reproduce_in_scene` is what the online phase calls with the perceived objects and the robot's start.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from lfd.errors import DataError
from lfd.geometry import compose, flat_pose
from lfd.learning.frames import WORLD, affine, pinned
from lfd.maths.gmr import learned_trajectory
from lfd.types import ActionPoint, LearnedTrajectory, MixtureModel, ObjectObservation

__all__ = ["FramedMixture", "product", "scene_frames", "reproduce_in_scene"]

_FLIP = np.diag([1.0, 1, 1, 1, -1, -1, -1, -1])  # q -> -q on a [t, pose] Gaussian


@dataclass(frozen=True)
class FramedMixture(MixtureModel):
    """A TP-GMM. The base fields (D = 8) are its product in ``reference_frames``; the learned trajectory's mixture.

    Attributes
    ----------
    frame_means : ndarray, shape (K, F, 8)
    frame_covariances : ndarray, shape (K, F, 8, 8)
    frame_names : tuple of str, length F
        ``("start", "left_pick_1", "left_place_1", ...)``: the task's object labels after ``start``.
    reference_frames : ndarray, shape (F, 7)
        The frames of the first aligned demonstration (the reference).
    """

    frame_means: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 8)))
    frame_covariances: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 8, 8)))
    frame_names: tuple[str, ...] = ()
    reference_frames: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))


def product(
    frame_means: np.ndarray, frame_covariances: np.ndarray, frames: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The product over frames of each component's Gaussians mapped to the world by ``frames`` (F, 7).

    Returns means (K, 8) and covariances (K, 8, 8). Each frame's quaternion block is put in the
    hemisphere of the first frame's before multiplying (q and -q are one rotation).
    """
    A, b = affine(frames)  # (F, 8, 8), (F, 8)
    mu = np.einsum("fij,kfj->kfi", A, frame_means) + b[None]  # (K, F, 8)
    sig = np.einsum("fij,kfjl,fml->kfim", A, frame_covariances, A)  # (K, F, 8, 8)
    flip = np.einsum("kfi,ki->kf", mu[..., 4:], mu[:, 0, 4:]) < 0  # (K, F)
    mu = np.where(flip[..., None], mu @ _FLIP, mu)
    sig = np.where(flip[..., None, None], _FLIP @ sig @ _FLIP, sig)
    prec = np.linalg.inv(sig)
    cov = np.linalg.inv(prec.sum(axis=1))
    mean = np.einsum("kij,kj->ki", cov, np.einsum("kfij,kfj->ki", prec, mu))
    return mean, 0.5 * (cov + np.swapaxes(cov, -1, -2))


def scene_frames(
    model: FramedMixture, start: np.ndarray | None, objects: Mapping[str, ObjectObservation]
) -> np.ndarray:
    """The frames (F, 7) of a new scene: ``start`` (None: the reference's) and the labelled objects' table frames."""
    out = []
    for j, name in enumerate(model.frame_names):
        if name == "start":
            out.append(model.reference_frames[j] if start is None else np.asarray(start, dtype=np.float64))
        elif name == "world":
            out.append(WORLD)
        elif name in objects:
            out.append(flat_pose(objects[name].pose))
        else:
            raise DataError(
                f"reproduce_in_scene: the task's frame {name!r} has no object in the scene: expected the labels "
                f"{[n for n in model.frame_names if n not in ('start', 'world')]}, received {sorted(objects)}. "
                "Pass the perceived objects under the task's labels (the match's mapping label -> object)."
            )
    return np.asarray(out)


def reproduce_in_scene(
    model: MixtureModel,
    t: np.ndarray,
    start: np.ndarray | None,
    objects: Mapping[str, ObjectObservation],
    action_points: Sequence[ActionPoint] = (),
) -> LearnedTrajectory:
    """An arm's trajectory in a new scene: the online phase's call after matching.

    Parameters
    ----------
    model : MixtureModel
        The arm's model (``Task.arms[arm].model``); a :class:`FramedMixture` (``gmm=tpgmm``) is multiplied
        in the scene's frames first, any other backend's mixture is regressed as it is.
    t : ndarray, shape (m,)
        The learned trajectory's times (``Task.arms[arm].trajectory.t``).
    start : ndarray, shape (7,), or None
        The robot's current pose: the start frame, and the first sample pinned to it. None: the demonstrated start.
    objects : mapping of str to ObjectObservation
        The perceived objects under the task's labels (``left_pick_1`` -> the box matched to it).
    action_points : sequence of ActionPoint
        The arm's ``Task.action_points[arm]``: each grasp pinned to ``pick``'s table frame composed with
        ``grasp_offset``, each release to ``place``'s with ``release_offset`` (exact where the objects are).
        Their indices are the gripper events, unchanged on the same time base.

    Returns
    -------
    LearnedTrajectory
        ``pose`` (m, 7), unit quaternions; ``covariance`` the GMR's, before pinning.
    """
    if isinstance(model, FramedMixture):
        mean, cov = product(model.frame_means, model.frame_covariances, scene_frames(model, start, objects))
        model = MixtureModel(model.priors, mean, cov)
    traj = learned_trajectory(model, np.asarray(t, dtype=np.float64))
    pins: dict[int, np.ndarray] = {} if start is None else {0: np.asarray(start, dtype=np.float64)}
    for ap in action_points:
        if ap.grasp_offset is not None and ap.pick in objects:
            pins[ap.grasp] = compose(flat_pose(objects[ap.pick].pose), ap.grasp_offset)
        if ap.release_offset is not None and ap.place in objects:
            pins[ap.release] = compose(flat_pose(objects[ap.place].pose), ap.release_offset)
    return LearnedTrajectory(traj.t, pinned(traj.pose, pins), traj.covariance)
