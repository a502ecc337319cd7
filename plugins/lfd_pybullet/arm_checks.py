"""Kinematic checks of one arm in the simulated cell: inverse kinematics along a path, IK branches, distances.

The arm is set to a configuration without a physics step (``resetJointState``), and pybullet's
closest points give its distance to the obstacles (every link's mesh and the suction cup), and
the held box's, moved with the tool. A query within the clearance costs about 0.1 ms on this
cell (pybullet's broad phase drops what is farther). Every call moves the arm: reset the world
before playing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd import geometry as geo

__all__ = ["ArmChecker"]


class ArmChecker:
    """Distances and inverse kinematics of ``arm`` in ``world`` (a :class:`~lfd_pybullet.world.World`)."""

    def __init__(self, world: Any, arm: str) -> None:
        self.world, self.arm = world, arm
        self.p, self.body, self.joints = world._client, world._arms[arm], world._joints[arm]
        self.lower, self.upper = world._limits[:, 0], world._limits[:, 1]
        self.held: tuple[int, np.ndarray] | None = None  # (box body, its pose in the tip frame)
        lay = world.layout
        self._table = (
            np.asarray(lay.table_center) - lay.table_size / 2,
            np.asarray(lay.table_center) + lay.table_size / 2,
        )
        self._table_top = float(lay.table_height)
        names = [self.p.getJointInfo(self.body, j)[12].decode() for j in range(self.p.getNumJoints(self.body))]
        self._arm_links = [j for j, n in enumerate(names) if n.endswith(("arm_link", "wrist_1_link", "wrist_2_link"))]

    def hold(self, name: str | None, box_pose: np.ndarray | None = None, tip_pose: np.ndarray | None = None) -> None:
        """Carry box ``name`` (at ``box_pose`` (7,) when the tip is at ``tip_pose`` (7,)); None: nothing."""
        if name is None or box_pose is None or tip_pose is None:
            self.held = None
            return
        self.held = (self.world._boxes[name], geo.relative(tip_pose, box_pose))

    def set(self, q: np.ndarray) -> np.ndarray:
        """Put the arm at ``q`` (n,) (and the held box with it); return the tip pose (7,)."""
        for j, a in zip(self.joints, q):
            self.p.resetJointState(self.body, j, float(a))
        state = self.p.getLinkState(self.body, self.world._tip[self.arm], computeForwardKinematics=1)
        tip = np.array([*state[4], *state[5]])
        if self.held is not None:
            pose = geo.compose(tip, self.held[1])
            self.p.resetBasePositionAndOrientation(self.held[0], pose[:3].tolist(), pose[3:].tolist())
        return tip

    def below_table(self, margin: float = 0.05) -> bool:
        """True when the elbow or the wrist, as set, is over the table and lower than ``margin`` above its top.

        (An elbow-down branch: the table would stop it. The meshes' convex hulls are too coarse to ask pybullet.)
        """
        if not self._arm_links:
            return False
        at = np.array([s[4] for s in self.p.getLinkStates(self.body, self._arm_links)])
        over = np.all((at[:, :2] > self._table[0]) & (at[:, :2] < self._table[1]), axis=1)
        return bool(np.any(over & (at[:, 2] < self._table_top + margin)))

    def distance(self, reach: float) -> float:
        """The smallest distance (m) of the arm and the held box to any obstacle, as set; ``reach`` if none nearer."""
        best = reach
        bodies = [self.body] + ([self.held[0]] if self.held is not None else [])
        for b in bodies:
            for obstacle in self.world.obstacle_bodies.values():
                for point in self.p.getClosestPoints(bodyA=b, bodyB=obstacle, distance=reach):
                    best = min(best, float(point[8]))
        return best

    def ik(self, pose: np.ndarray, seed: np.ndarray, rounds: int = 2) -> np.ndarray:
        """Inverse kinematics of the tip ``pose`` (7,) from ``seed`` (n,), clipped to the joint limits."""
        q = np.asarray(seed, float)
        for _ in range(rounds):
            self.set(q)
            q = np.clip(self.world._ik(self.arm, pose), self.lower, self.upper)
        return q

    def follow(self, poses: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """Configurations (k, n) along tip ``poses`` (k, 7), each from the one before (as the controller does)."""
        out, q = [], np.asarray(seed, float)
        for pose in poses:
            q = self.ik(pose, q, rounds=1)
            out.append(q)
        return np.array(out)

    def pose_error(self, q: np.ndarray, pose: np.ndarray) -> tuple[float, float]:
        """How far (m, degrees) the tip at ``q`` is from ``pose`` (7,)."""
        from lfd import quaternion as quat

        tip = self.set(q)
        return float(np.linalg.norm(tip[:3] - pose[:3])), float(quat.angle_deg(tip[3:], pose[3:]))

    def branches(self, pose: np.ndarray, rng: np.random.Generator, tries: int = 24) -> list[np.ndarray]:
        """Distinct IK solutions (n,) of the tip ``pose`` (7,), from random seeds (the arm's IK branches)."""
        found: list[np.ndarray] = []
        for _ in range(tries):
            q = self.ik(pose, rng.uniform(self.lower, self.upper), rounds=6)
            err, ang = self.pose_error(q, pose)
            if err < 2e-3 and ang < 2.0 and all(np.max(np.abs(q - f)) > 0.3 for f in found):
                found.append(q)
        return found

    def path_distances(self, q: np.ndarray, held: Sequence[Any], reach: float) -> np.ndarray:
        """The distance (m) to the obstacles at each configuration (k, n).

        ``held[i]`` is (box name, box pose, tip pose) or None.
        """
        out = np.empty(len(q))
        for i, (row, h) in enumerate(zip(q, held)):
            self.hold(*(h if h is not None else (None,)))
            self.set(row)
            out[i] = self.distance(reach)
        self.hold(None)
        return out
