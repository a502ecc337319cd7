"""What the simulated cell shows of itself: its links' poses and names, the robot's URDF, the boxes, pictures.

A mixin of :class:`lfd_pybullet.world.World` (the readings that move nothing).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.types import ObjectObservation
from lfd_pybullet import overlay
from lfd_pybullet.layout import WorldLayout, task_checks
from lfd_pybullet.quiet import pybullet

__all__ = ["CellViews"]


class CellViews:
    """Readings of the cell: link poses, joint names and angles, boxes, the URDF and pictures."""

    _client: Any
    _arms: dict[str, int]
    _joints: dict[str, list[int]]
    _boxes: dict[str, int]
    _sizes: dict[str, np.ndarray]
    layout: WorldLayout
    robot: Any

    def link_pose(self, arm: str, link: str | None = None) -> np.ndarray | None:
        """World pose (7,) of ``arm``'s link ``link`` (None: the root); None when the model has no such link."""
        p, body = self._client, self._arms[arm]
        if link is None:
            pos, q = p.getBasePositionAndOrientation(body)
            return np.array([*pos, *q])
        for j in range(p.getNumJoints(body)):
            if p.getJointInfo(body, j)[12].decode() == link:
                state = p.getLinkState(body, j, computeForwardKinematics=1)
                return np.array([*state[4], *state[5]])
        return None

    def link_frames(self, arm: str) -> dict[str, np.ndarray]:
        """World pose (7,) of every link of ``arm``'s model, named ``<arm>_<link>`` (lfd_pybullet.robot_view)."""
        from lfd_pybullet.robot_view import link_frames

        return link_frames(self._client, self._arms[arm], arm)

    def link_parents(self, arm: str) -> dict[str, str]:
        """Each link of ``arm``'s model and its parent link; the root's is ``world``."""
        from lfd_pybullet.robot_view import link_parents

        return link_parents(self._client, self._arms[arm], arm)

    def robot_description(self) -> str:
        """The URDF of both arms at their mounts, links prefixed with the arm (lfd_pybullet.robot_view)."""
        from lfd_pybullet.robot_view import cell_urdf

        mounts = {arm: next(iter(self.link_frames(arm).values())) for arm in self._arms}  # root links first
        return cell_urdf(self.robot.urdf_text, mounts)

    def joint_names(self, arm: str) -> list[str]:
        """The names of ``arm``'s moving joints, prefixed with the arm (``left_shoulder_pan_joint``, ...)."""
        info = [self._client.getJointInfo(self._arms[arm], j) for j in self._joints[arm]]
        return [f"{arm}_{i[1].decode()}" for i in info]

    def joints(self, arm: str) -> np.ndarray:
        """Measured joint angles (n_joints,), radians."""
        return np.array([s[0] for s in self._client.getJointStates(self._arms[arm], self._joints[arm])])

    def object_poses(self) -> dict[str, np.ndarray]:
        """Current pose (7,) of every box, by name."""
        get = self._client.getBasePositionAndOrientation
        return {name: np.array([*pos, *q]) for name, (pos, q) in ((n, get(b)) for n, b in self._boxes.items())}

    def objects(self) -> tuple[ObjectObservation, ...]:
        """The true boxes (pose and size) as :class:`ObjectObservation`."""
        poses = self.object_poses()
        return tuple(ObjectObservation(n, poses[n], self._sizes[n]) for n in self._boxes)

    def checks(self) -> tuple[dict[str, bool], dict[str, float]]:
        """The assembly's success checks on the current box poses (see :func:`task_checks`)."""
        return task_checks(self.layout, self.object_poses())

    def render(
        self,
        width: int = 320,
        height: int = 240,
        eye: Sequence[float] = overlay.EYE,
        target: Sequence[float] = overlay.TARGET,
        fov_deg: float = overlay.FOV_DEG,
    ) -> np.ndarray:
        """Picture of the cell (TinyRenderer, works headless): ndarray (height, width, 3) uint8."""
        p = self._client
        view = p.computeViewMatrix(list(eye), list(target), [0, 0, 1])
        proj = p.computeProjectionMatrixFOV(fov_deg, width / height, 0.05, 10.0)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj, renderer=pybullet.ER_TINY_RENDERER)
        return np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()
