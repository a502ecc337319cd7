"""When does a vacuum gripper seal on a box? Pure geometry, shared by the world and its tests.

The suction face looks along the tool's z axis. It seals on the box face that
looks back at it when the face is at most :data:`GRASP_DISTANCE_M` away (or
pressed up to 1 cm in) and the cup's centre lies over that face (plus a small margin).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from lfd.quaternion import conjugate, rotate

#: The vacuum holds a box when its suction face is at most this far from a box face.
GRASP_DISTANCE_M = 0.006
FOOTPRINT_MARGIN_M = 0.005
_PRESSED_IN_M = 0.01
JOINT_FIXED = 4  # pybullet.JOINT_FIXED; this module does not import pybullet


def gap_to_face(tip: np.ndarray, pose: np.ndarray, size: np.ndarray) -> tuple[float, bool]:
    """Distance (m) from the suction face at ``tip`` (7,) to the facing face of a box.

    Parameters
    ----------
    tip, pose : ndarray, shape (7,)
        Tool-tip pose and box pose.
    size : ndarray, shape (3,)

    Returns
    -------
    gap : float
        Positive above the face, negative when pressed into it.
    over : bool
        True when the tip lies over the face (within :data:`FOOTPRINT_MARGIN_M`).
    """
    inverse = conjugate(pose[3:])
    local = rotate(inverse, tip[:3] - pose[:3])
    direction = rotate(inverse, rotate(tip[3:], [0.0, 0.0, 1.0]))  # where the suction face looks
    axis = int(np.argmax(np.abs(direction)))
    half = np.asarray(size, float) / 2.0
    gap = float(-np.sign(direction[axis]) * local[axis] - half[axis])
    others = [i for i in range(3) if i != axis]
    return gap, bool(np.all(np.abs(local[others]) <= half[others] + FOOTPRINT_MARGIN_M))


def box_under_tip(
    tip: np.ndarray, boxes: Mapping[str, tuple[np.ndarray, np.ndarray]], skip: Iterable[str | None] = ()
) -> str | None:
    """Name of the box (``{name: (pose (7,), size (3,))}``) the vacuum at ``tip`` seals on, or None."""
    skip = set(skip)
    for name, (pose, size) in boxes.items():
        if name in skip:
            continue
        gap, over = gap_to_face(np.asarray(tip, float), np.asarray(pose, float), size)
        if over and -_PRESSED_IN_M <= gap <= GRASP_DISTANCE_M:
            return name
    return None


class VacuumGripper:
    """One arm's vacuum in a pybullet world: a fixed constraint while it holds a box.

    Parameters
    ----------
    client : pybullet_utils.bullet_client.BulletClient
    arm_body, tip_link, cup_link : int
        The arm's body id, its ``vacuum_tip`` link (suction face) and ``vacuum_gripper`` link (the cup).
    hold_force : float
        Largest force (N) the seal transmits.
    """

    def __init__(self, client: Any, arm_body: int, tip_link: int, cup_link: int, hold_force: float = 400.0) -> None:
        self._p, self._arm, self._tip, self._cup = client, arm_body, tip_link, cup_link
        self._hold_force = hold_force
        self.on = False
        self.held: str | None = None
        self._constraint: int | None = None
        self._box_body: int | None = None

    def seal(
        self, tip: np.ndarray, boxes: Mapping[str, tuple[int, np.ndarray, np.ndarray]], skip: Iterable[str | None] = ()
    ) -> bool:
        """Hold the box under ``tip`` (7,) if there is one; ``boxes`` is ``{name: (body, pose, size)}``."""
        name = box_under_tip(tip, {n: (pose, size) for n, (_, pose, size) in boxes.items()}, skip)
        if name is None:
            return False
        p, body = self._p, boxes[name][0]
        state = p.getLinkState(self._arm, self._tip, computeForwardKinematics=1)
        box_pos, box_q = p.getBasePositionAndOrientation(body)
        inv_pos, inv_q = p.invertTransform(state[4], state[5])
        rel_pos, rel_q = p.multiplyTransforms(inv_pos, inv_q, box_pos, box_q)  # the box in the tip frame
        self._constraint = p.createConstraint(
            self._arm, self._tip, body, -1, JOINT_FIXED, [0, 0, 0], rel_pos, [0, 0, 0], rel_q, [0, 0, 0, 1]
        )
        p.changeConstraint(self._constraint, maxForce=self._hold_force)
        p.setCollisionFilterPair(self._arm, body, self._cup, -1, 0)  # the sealed cup does not push its box
        self.held, self._box_body = name, body
        return True

    def release(self, box_alive: bool = True) -> None:
        """Let go of the held box (it falls under physics)."""
        if self._constraint is not None:
            self._p.removeConstraint(self._constraint)
            if box_alive:
                self._p.setCollisionFilterPair(self._arm, self._box_body, self._cup, -1, 1)
        self._constraint, self.held, self._box_body = None, None, None


class Grippers:
    """The vacuum grippers of :class:`lfd_pybullet.world.World`'s arms (a mixin): switch, read, seal."""

    _vacuum: dict[str, VacuumGripper]
    _boxes: dict[str, int]
    _sizes: dict[str, np.ndarray]

    object_poses: Callable[[], dict[str, np.ndarray]]  # the world's (declared here for the type checker)
    ee_pose: Callable[[str], np.ndarray]

    def gripper(self, arm: str) -> bool:
        """True while ``arm``'s vacuum is switched on."""
        return self._vacuum[arm].on

    def held(self, arm: str) -> str | None:
        """Name of the box ``arm`` holds, or None."""
        return self._vacuum[arm].held

    def set_gripper(self, arm: str, on: bool) -> bool:
        """Switch ``arm``'s vacuum on or off; return True when it now holds a box.

        Switched on away from any box, the vacuum stays armed and seals as soon as its
        suction face comes within :data:`GRASP_DISTANCE_M` of a box face.
        """
        vacuum = self._vacuum[arm]
        vacuum.on = bool(on)
        if not on:
            vacuum.release(box_alive=vacuum.held in self._boxes)
            return False
        return vacuum.held is not None or self._seal(arm)

    def _seal(self, arm: str) -> bool:
        poses = self.object_poses()
        boxes = {n: (self._boxes[n], poses[n], self._sizes[n]) for n in poses}
        return self._vacuum[arm].seal(self.ee_pose(arm), boxes, skip=[v.held for v in self._vacuum.values()])
