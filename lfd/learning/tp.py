"""A task-parameterised mixture (``gmm=tpgmm``) reproduced in a new scene: the product of its frames' GMR.

A :class:`~lfd.maths.tp.FramedMixture` holds a Gaussian per component and frame (:mod:`lfd.learning.frames`).
In a new scene, each frame's regression on time is mapped to the world with that frame's pose there and the
frames' Gaussians are multiplied (:func:`lfd.maths.tp.framed_trajectory`); the action points are then pinned
to the objects (:func:`lfd.learning.frames.pinned`), so that every grasp and release sits where its object is.

:func:`reproduce_in_scene` is what the online phase calls with the perceived objects and the robot's start.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from lfd.errors import DataError
from lfd.geometry import compose, flat_pose
from lfd.learning.frames import WORLD, pinned
from lfd.maths.gmr import learned_trajectory
from lfd.maths.tp import FramedMixture, framed_trajectory
from lfd.types import ActionPoint, LearnedTrajectory, MixtureModel, ObjectObservation

__all__ = ["FramedMixture", "scene_frames", "reproduce_in_scene"]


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

    Returns
    -------
    LearnedTrajectory
        ``pose`` (m, 7), unit quaternions; ``covariance`` the GMR's, before pinning.
    """
    t = np.asarray(t, dtype=np.float64)
    if isinstance(model, FramedMixture):
        traj = framed_trajectory(model, t, scene_frames(model, start, objects))
    else:
        traj = learned_trajectory(model, t)
    pins: dict[int, np.ndarray] = {} if start is None else {0: np.asarray(start, dtype=np.float64)}
    for ap in action_points:
        if ap.grasp_offset is not None and ap.pick in objects:
            pins[ap.grasp] = compose(flat_pose(objects[ap.pick].pose), ap.grasp_offset)
        if ap.release_offset is not None and ap.place in objects:
            pins[ap.release] = compose(flat_pose(objects[ap.place].pose), ap.release_offset)
    return LearnedTrajectory(traj.t, pinned(traj.pose, pins), traj.covariance)
