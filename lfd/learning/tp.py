"""A task-parameterised mixture (``gmm=tpgmm``) reproduced in a new scene: the product of its frames' GMR.

A :class:`~lfd.maths.tp.FramedMixture` holds a Gaussian per component and frame (:mod:`lfd.learning.frames`).
In a new scene, each frame's regression on time is mapped to the world with that frame's pose there and the
frames' Gaussians are multiplied (:func:`lfd.maths.tp.framed_trajectory`); the action points are then pinned
to the objects (:func:`lfd.learning.frames.pinned`), so that every grasp and release sits where its object is.
Where the frames disagree beyond their spreads (:func:`trusted_product`), the arm takes the world mixture's
trajectory instead, with a WARNING.

:func:`reproduce_in_scene` is what the online phase calls with the perceived objects and the robot's start.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence

import numpy as np

from lfd.errors import DataError
from lfd.geometry import compose, flat_pose
from lfd.learning.frames import WORLD, pinned
from lfd.maths.gmr import learned_trajectory
from lfd.maths.tp import FramedMixture, frame_disagreement, frame_gaussians, product_trajectory
from lfd.types import ActionPoint, LearnedTrajectory, MixtureModel, ObjectObservation

__all__ = ["FramedMixture", "scene_frames", "reproduce_in_scene", "trusted_product"]

log = logging.getLogger(__name__)

#: The product is not trusted where it lies this many standard deviations from every frame's prediction
#: (measured: at most 3.1 in the synthetic scenes where TP-GMM wins, 57 and 64 on the simulated cell's
#: two arms at 20 cm and 45 degrees, fitted on 2 demonstrations) ...
UNSUPPORTED_SD = 6.0
#: ... or where one of its steps is this many times the world mixture's largest (1.0 in the synthetic
#: scenes; 9.6 and 4.3 on the simulated cell).
STEP_RATIO = 2.0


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
    arm: str = "arm",
) -> LearnedTrajectory:
    """An arm's trajectory in a new scene: the online phase's call after matching.

    Parameters
    ----------
    model : MixtureModel
        The arm's model (``Task.arms[arm].model``); a :class:`FramedMixture` (``gmm=tpgmm``) is regressed in
        the scene's frames, any other backend's mixture as it is (then only the pins adapt it).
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
    arm : str
        The arm's name, for the WARNING where the frames disagree and the world-frame reproduction is used
        instead (:func:`trusted_product`).

    Returns
    -------
    LearnedTrajectory
        ``pose`` (m, 7), unit quaternions; ``covariance`` the GMR's, before pinning.
    """
    t = np.asarray(t, dtype=np.float64)
    traj = learned_trajectory(model, t)  # the world mixture's: any other backend's, and the fallback
    if isinstance(model, FramedMixture):
        traj = trusted_product(model, t, scene_frames(model, start, objects), traj, arm)
    pins: dict[int, np.ndarray] = {} if start is None else {0: np.asarray(start, dtype=np.float64)}
    for ap in action_points:
        if ap.grasp_offset is not None and ap.pick in objects:
            pins[ap.grasp] = compose(flat_pose(objects[ap.pick].pose), ap.grasp_offset)
        if ap.release_offset is not None and ap.place in objects:
            pins[ap.release] = compose(flat_pose(objects[ap.place].pose), ap.release_offset)
    return LearnedTrajectory(traj.t, pinned(traj.pose, pins), traj.covariance)


def trusted_product(
    model: FramedMixture, t: np.ndarray, frames: np.ndarray, world: LearnedTrajectory, arm: str = "arm"
) -> LearnedTrajectory:
    """The frames' product (TP-GMR) in the scene ``frames`` (F, 7), or ``world`` where it is not trusted.

    Not trusted: somewhere it lies over :data:`UNSUPPORTED_SD` standard deviations from every frame's
    prediction (confident frames that disagree: too few demonstrations moved that object), or one of its
    steps is over :data:`STEP_RATIO` times the world mixture's largest. Then the whole arm takes the world
    mixture's trajectory (the learned path, pinned to the action points as any other backend's), with a
    WARNING naming the arm, the first such sample's time and how far apart the frames were there.
    """
    means, covs = frame_gaussians(model, t, frames)
    traj = product_trajectory(t, means, covs)
    sd, metres = frame_disagreement(means, covs, traj.pose)
    step = np.linalg.norm(np.diff(traj.pose[:, :3], axis=0), axis=1)
    limit = STEP_RATIO * max(float(np.linalg.norm(np.diff(world.pose[:, :3], axis=0), axis=1).max()), 1e-6)
    bad = (sd > UNSUPPORTED_SD) | np.r_[False, step > limit]
    if not bad.any():
        return traj
    i, w = int(np.argmax(bad)), int(np.argmax(np.where(bad, sd, -1.0)))
    log.warning(
        "gmm=tpgmm: the %s arm's frames disagree from %.2f s on (worst at %.2f s: their predicted positions "
        "%.0f mm apart, the product %.1f standard deviations from every frame's, over %.1f; its largest step "
        "%.0f mm, the learned path's %.0f mm): the arm falls back to the world-frame reproduction (the learned "
        "path pinned to the perceived action points). Demonstrations in which the objects moved more let the "
        "frames learn where they matter.",
        arm,
        t[i],
        t[w],
        1e3 * metres[w],
        sd[w],
        UNSUPPORTED_SD,
        1e3 * step.max(),
        1e3 * limit / STEP_RATIO,
    )
    return world
