"""The simulated dual-arm work cell in pybullet (DIRECT by default, GUI on request).

A fixed torso with two arms (UR10 by default, see :mod:`lfd_pybullet.robots`)
faces a table with the boxes of :class:`~lfd_pybullet.layout.WorldLayout`. Each
arm carries a vacuum gripper; when switched on with the suction face on (or
within :data:`GRASP_DISTANCE_M` of) a box face, the box is held by a fixed
constraint; switched off, the box is released and falls under physics.
The arms are physically stepped: a pose target goes through inverse kinematics
(``calculateInverseKinematics``) to joint position motors, and what the robot
"senses" is its forward kinematics (``getLinkState``) and its joint encoders.

Typical use (the executor, the sim source)::

    world = World(robot="ur10")                  # builds everything once
    world.reset()                                # boxes at rest, arms at home
    for pose in trajectory:                      # (7,) tool-tip poses
        world.move_ee("left", pose, steps=2)     # IK + 2 physics steps
    world.set_gripper("left", True)              # -> True when it holds a box
    poses = world.object_poses()                 # {"A": (7,), ...}
    image = world.render(320, 240)               # (240, 320, 3) uint8
    world.close()
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from lfd.errors import StageUnavailableError
from lfd.quaternion import from_axis_angle
from lfd.types import ObjectObservation
from lfd_pybullet.bodies import Vector, box_body, place_boxes
from lfd_pybullet.cell_views import CellViews
from lfd_pybullet.layout import (
    DEFAULT_OBJECTS,
    TOOL_DOWN,
    BoxSpec,
    WorldLayout,
    goal_poses,
    layout_from_params,
    task_checks,
)
from lfd_pybullet.quiet import connect, display_available, pybullet
from lfd_pybullet.robots import ROBOTS, RobotModel, robot_model
from lfd_pybullet.vacuum import GRASP_DISTANCE_M, Grippers, VacuumGripper

__all__ = [
    "World",
    "WorldLayout",
    "BoxSpec",
    "DEFAULT_OBJECTS",
    "TOOL_DOWN",
    "ARMS",
    "GRASP_DISTANCE_M",
    "layout_from_params",
    "goal_poses",
    "task_checks",
    "display_available",
    "ROBOTS",
]

ARMS = ("left", "right")
_HOLD_FORCE_N = 400.0


class World(CellViews, Grippers):
    """The simulated cell. Build once (URDF loading is the slow part), :meth:`reset` between runs.

    Parameters
    ----------
    layout : WorldLayout, optional
        Table, torso, mounts, home poses and boxes; default :func:`layout_from_params` ().
    robot : {"ur10", "ur5", "kuka_iiwa"}
        Arm model of both arms.
    gui : bool
        Open the pybullet GUI (needs a display) and run in real time; else DIRECT (headless).
    timestep : float
        Physics step in seconds (default 1/250 s: two steps per 125 Hz controller tick).

    Attributes
    ----------
    layout : WorldLayout
    robot : RobotModel
        The model actually loaded (``kuka_iiwa`` if ``ur10`` fell back).
    n_joints : int
    time : float
        Simulated seconds since the last :meth:`reset`.
    """

    def __init__(
        self, layout: WorldLayout | None = None, robot: str = "ur10", gui: bool = False, timestep: float = 1.0 / 250.0
    ) -> None:
        if gui and not display_available():
            raise StageUnavailableError(
                "The pybullet GUI was requested (gui=true) but no display is available: expected the "
                "DISPLAY or WAYLAND_DISPLAY environment variable, received neither. Run headless with "
                "gui=false (DIRECT mode), or start a display server (e.g. 'xvfb-run python -m lfd ...')."
            )
        self.layout = layout if layout is not None else layout_from_params()
        self.robot: RobotModel = robot_model(robot)
        self.gui = bool(gui)
        self.timestep = float(timestep)
        self.time = 0.0
        self._client = connect(gui)  # without pybullet's argv[0]= on the console
        self._tmp = tempfile.TemporaryDirectory(prefix="lfd_pybullet_")
        self._arms: dict[str, int] = {}
        self._joints: dict[str, list[int]] = {}
        self._tip: dict[str, int] = {}
        self._home_q: dict[str, np.ndarray] = {}
        self._vacuum: dict[str, VacuumGripper] = {}
        self._boxes: dict[str, int] = {}
        self._saved_boxes: dict[str, int] = {}
        self._sizes: dict[str, np.ndarray] = {}
        self.obstacle_bodies: dict[str, int] = {}  # static boxes the demonstrations never saw (obstacles.py)
        self._wall = time.perf_counter()
        self._build()

    # ---- building -----------------------------------------------------------------
    def _build(self) -> None:
        p = self._client
        if self.gui:
            p.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0)
        p.setGravity(0, 0, -9.81)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.timestep, numSolverIterations=50, deterministicOverlappingPairs=1
        )
        lay = self.layout
        self._static_box((0, 0, -0.05), (10, 10, 0.1), (0.6, 0.6, 0.6, 1))  # floor
        table_half = (*lay.table_size / 2.0, lay.table_height / 2.0)
        self._table = self._static_box(
            (*lay.table_center, lay.table_height / 2.0), np.multiply(table_half, 2), (0.55, 0.4, 0.25, 1)
        )
        torso = self._static_box((0, 0, lay.torso_size[2] / 2.0), lay.torso_size, (0.3, 0.3, 0.35, 1))
        urdf = Path(self._tmp.name) / f"{self.robot.name}_vacuum.urdf"
        urdf.write_text(self.robot.urdf_text)
        base_q = from_axis_angle([0, 0, 1], self.robot.base_yaw)
        for arm in ARMS:
            body = p.loadURDF(str(urdf), lay.arm_mounts[arm].tolist(), base_q.tolist(), useFixedBase=True)
            self._arms[arm] = body
            info = [p.getJointInfo(body, j) for j in range(p.getNumJoints(body))]
            self._joints[arm] = [i[0] for i in info if i[2] != pybullet.JOINT_FIXED]
            self._tip[arm] = next(i[0] for i in info if i[12].decode() == self.robot.tip_link)
            cup = next(i[0] for i in info if i[12].decode() == "vacuum_gripper")
            self._vacuum[arm] = VacuumGripper(p, body, self._tip[arm], cup, _HOLD_FORCE_N)
            self._limits = np.array([[i[8], i[9]] for i in info if i[2] != pybullet.JOINT_FIXED])
            self._forces = [max(float(i[10]), 50.0) for i in info if i[2] != pybullet.JOINT_FIXED]
            self._home_q[arm] = self._solve_home(arm)
            for link in range(-1, len(info)):  # the bolted-on base resting on the torso: no contact to solve
                p.setCollisionFilterPair(torso, body, -1, link, 0)
        self.n_joints = len(self._joints["left"])
        self._place_boxes(lay.observations(), rest_on_table=True)
        self._initial_state: int | None = None
        self.reset()

    def _static_box(self, center: Vector, size: Vector, rgba: Sequence[float]) -> int:
        return box_body(self._client, size, 0.0, rgba, center)

    def _solve_home(self, arm: str) -> np.ndarray:
        """Joint angles of the home pose, by IK from the model's seed (same branch every run)."""
        p, body = self._client, self._arms[arm]
        q = np.array(self.robot.seed_joints, float)
        for _ in range(60):
            for j, a in zip(self._joints[arm], q):
                p.resetJointState(body, j, a)
            q = np.array(self._ik(arm, self.layout.home[arm]))
        # a joint a whole turn outside its range (the iiwa's flange) is the same pose a turn back inside it
        lower, upper = self._limits[:, 0], self._limits[:, 1]
        q = np.where((q < lower) & (q + 2 * np.pi <= upper), q + 2 * np.pi, q)
        return np.where((q > upper) & (q - 2 * np.pi >= lower), q - 2 * np.pi, q)

    def _place_boxes(self, objects: Sequence[ObjectObservation], rest_on_table: bool) -> None:
        place_boxes(self._client, self._boxes, self._sizes, objects, self.layout, rest_on_table)

    # ---- the run ------------------------------------------------------------------
    def reset(
        self, objects: Sequence[ObjectObservation] | None = None, rest_on_table: bool = True, settle_s: float = 0.1
    ) -> None:
        """Start a new run: grippers off, arms at home, boxes at rest.

        Parameters
        ----------
        objects : sequence of ObjectObservation, optional
            The boxes to place (created, resized or removed to match). None restores the
            layout's boxes from a saved state, bit-for-bit the same every time.
        rest_on_table : bool
            Stand each given box flat on the table top, keeping its x, y and yaw (a
            perceived pose with camera noise would otherwise float or sink).
        settle_s : float
            Simulated seconds to let the boxes settle (not counted in :attr:`time`).
        """
        p = self._client
        for arm in ARMS:
            self.set_gripper(arm, False)
        restore = objects is None and self._initial_state is not None and self._saved_boxes == self._boxes
        if restore:
            p.restoreState(self._initial_state)
        else:
            self._place_boxes(self.layout.observations() if objects is None else objects, rest_on_table)
            for arm in ARMS:
                for j, a in zip(self._joints[arm], self._home_q[arm]):
                    p.resetJointState(self._arms[arm], j, a)
            for arm in ARMS:
                self.set_joint_targets(arm, self._home_q[arm])
            for _ in range(int(round(settle_s / self.timestep))):
                p.stepSimulation()
            if objects is None:  # the layout's start state, restored bit-for-bit from now on
                self._initial_state, self._saved_boxes = p.saveState(), dict(self._boxes)
        for arm in ARMS:
            self.set_joint_targets(arm, self._home_q[arm])
        self.time = 0.0
        self._wall = time.perf_counter()

    def home_pose(self, arm: str) -> np.ndarray:
        """Home / retreat pose (7,) of ``arm``'s tool tip (tool pointing down)."""
        return np.array(self.layout.home[arm], float)

    def _ik(self, arm: str, pose: np.ndarray) -> list[float]:
        return self._client.calculateInverseKinematics(
            self._arms[arm],
            self._tip[arm],
            list(pose[:3]),
            list(pose[3:7]),
            maxNumIterations=30,
            residualThreshold=1e-5,
        )

    def set_joint_targets(self, arm: str, q: Vector) -> None:
        """Command the joint position motors of ``arm`` (radians, (n_joints,))."""
        self._client.setJointMotorControlArray(
            self._arms[arm],
            self._joints[arm],
            pybullet.POSITION_CONTROL,
            targetPositions=list(q),
            forces=self._forces,
            positionGains=[0.3] * self.n_joints,
        )

    def set_ee_target(self, arm: str, pose: Sequence[float]) -> np.ndarray:
        """Inverse kinematics of a tip pose (7,), clipped to the joint limits, sent to the motors.

        Returns the commanded joint angles (n_joints,). Call :meth:`step` to move.
        """
        q = np.clip(self._ik(arm, np.asarray(pose, float)), self._limits[:, 0], self._limits[:, 1])
        self.set_joint_targets(arm, q)
        return q

    def move_ee(self, arm: str, pose: Sequence[float], steps: int = 1) -> np.ndarray:
        """Drive ``arm``'s tool tip towards ``pose`` (7,) for ``steps`` physics steps; return its pose (7,)."""
        self.set_ee_target(arm, pose)
        self.step(steps)
        return self.ee_pose(arm)

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps (real time in GUI mode); an armed vacuum seals on contact."""
        p = self._client
        for _ in range(n):
            p.stepSimulation()
        self.time += n * self.timestep
        for arm in ARMS:
            if self._vacuum[arm].on and self._vacuum[arm].held is None:
                self._seal(arm)
        if self.gui:  # pace the window like the real robot
            ahead = self.time - (time.perf_counter() - self._wall)
            if ahead > 0:
                time.sleep(ahead)

    # ---- sensors ------------------------------------------------------------------
    def ee_pose(self, arm: str) -> np.ndarray:
        """Tool-tip pose (7,) from forward kinematics of the measured joint angles."""
        state = self._client.getLinkState(self._arms[arm], self._tip[arm], computeForwardKinematics=1)
        return np.array([*state[4], *state[5]])

    # ---- pictures and shutdown ----------------------------------------------------
    def close(self) -> None:
        """Disconnect from pybullet and delete the generated URDF. Safe to call twice."""
        if getattr(self, "_client", None) is not None:
            try:  # noqa: SIM105 (no contextlib: close() also runs from __del__ at interpreter exit)
                self._client.disconnect()
            except pybullet.error:
                pass
            self._client = None
            self._tmp.cleanup()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:  # noqa: SIM105 (plain try: module globals may be gone at interpreter exit)
            self.close()
        except Exception:
            pass
