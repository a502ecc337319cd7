"""What the pybullet executor can do beyond preview and execute: the robot's joints, frames and limits.

The robot exports (``stage=export``) ask for them: the joint trajectory a preview commanded
(:meth:`RobotAbilities.joint_plan`), the model's joint limits, its home configuration, forward
kinematics, the frames a robot program needs, contacts of an exported program, and a replay of
joint trajectories on the cell. A mixin of :class:`lfd_pybullet.executor.PybulletExecutor`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lfd import geometry as geo
from lfd.types import ExecutionReport, ObjectObservation, Task

__all__ = ["RobotAbilities"]


class RobotAbilities:
    """The joint plans, limits, frames and replays of the simulated cell's arms (see module docstring)."""

    last_commands_: dict[str, list[tuple[float, np.ndarray, bool]]]
    last_boxes_at_turn_: dict[str, dict[str, np.ndarray]]

    _world: Callable[[str], Any]  # the executor's (declared here for the type checker)
    _run: Callable[..., ExecutionReport]

    def joint_plan(
        self, task: Task, scene: Sequence[ObjectObservation]
    ) -> tuple[ExecutionReport, dict[str, dict[str, Any]]]:
        """The joint trajectory of each arm that performs ``task`` on ``scene``, from IK on the robot model.

        The task is previewed (no frames) and the controller's commands are kept: per arm
        ``names`` (the arm's joints), ``t`` (k,) seconds from the start, ``q`` (k, n_joints)
        radians and ``gripper`` (k,) bool. Returns the preview's report with them.
        """
        world = self._world("preview")
        report = self._run(world, task, scene, render=False)
        plans = {}
        for arm, ticks in self.last_commands_.items():
            plans[arm] = {
                "names": world.joint_names(arm),
                "t": np.array([c[0] for c in ticks]),
                "q": np.array([c[1] for c in ticks]),
                "gripper": np.array([c[2] for c in ticks], bool),
                "boxes_at_turn": dict(self.last_boxes_at_turn_.get(arm, {})),
            }
        return report, plans

    def joint_limits(self, arm: str) -> dict[str, Any]:
        """The joint limits of ``arm``'s model that an exported program keeps (:mod:`lfd_pybullet.limits`):
        ``robot``, ``names``, ``lower``, ``upper``, ``velocity``, ``acceleration`` and ``source``."""
        from lfd_pybullet.limits import joint_limits

        world = self._world("preview")
        p, body = world._client, world._arms[arm]
        info = [p.getJointInfo(body, j) for j in world._joints[arm]]
        limits = joint_limits(
            world.robot.name,
            np.array([i[8] for i in info]),
            np.array([i[9] for i in info]),
            np.array([i[11] for i in info]),
        )
        return {**limits, "names": world.joint_names(arm)}

    def home_joints(self, arm: str) -> np.ndarray:
        """The joint configuration (n,) of ``arm`` at the cell's home pose: where each run starts."""
        return np.array(self._world("preview")._home_q[arm], float)

    def tip_poses(self, arm: str, q: np.ndarray) -> np.ndarray:
        """Forward kinematics of the robot model: the tool tip's world pose (k, 7) at each configuration (k, n)."""
        world = self._world("preview")
        p, body = world._client, world._arms[arm]
        out = []
        for row in np.atleast_2d(np.asarray(q, float)):
            for j, a in zip(world._joints[arm], row):
                p.resetJointState(body, j, a)
            out.append(world.ee_pose(arm))
        world.reset()
        return np.array(out)

    def program_collisions(
        self,
        scene: Sequence[ObjectObservation],
        programs: dict[str, dict[str, Any]],
        boxes_at_turn: dict[str, dict[str, np.ndarray]],
        obstacles: Sequence[ObjectObservation] = (),
    ) -> list[dict[str, Any]]:
        """Contacts of an exported program's holds and approaches (:mod:`lfd_pybullet.program_check`)."""
        from lfd_pybullet.program_check import program_collisions

        return program_collisions(self._world("preview"), scene, obstacles, programs, boxes_at_turn)

    def robot_frames(self, arm: str) -> dict[str, np.ndarray]:
        """The robot's frames a robot program needs: ``base`` (7,), the controller's base frame in the world
        (UR: the ``base`` link, turned half a turn from ``base_link``), and ``tcp`` (7,), the tool tip in the
        flange frame (``tool0``; the last link for other models)."""
        world = self._world("preview")
        world.reset()
        base = world.link_pose(arm, "base")
        base = world.link_pose(arm) if base is None else base
        flange = world.link_pose(arm, "tool0")
        tip = world.ee_pose(arm)
        return {"base": base, "tcp": geo.relative(tip if flange is None else flange, tip)}

    def replay(
        self, task: Task, scene: Sequence[ObjectObservation], plans: dict[str, dict[str, Any]]
    ) -> ExecutionReport:
        """Drive the arms through given joint trajectories (``joint_plan``'s form) and check the task's success."""
        from lfd_pybullet.joints import replay

        return replay(self, self._world("execute"), task, scene, plans)
