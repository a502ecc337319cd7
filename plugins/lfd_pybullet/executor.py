"""Executor ``pybullet``: the learned task played on the simulated dual-arm cell.

The cell (:class:`lfd_pybullet.world.World`) is reset with the boxes where the
scene perception saw them, stood flat on the table; the reproduction adapts to
the boxes so placed (perceived x, y, yaw and size; height from the table). It is the
one of :func:`lfd.online.reproduction.reproduce`: each arm's learned trajectory, adapted to
the perceived objects (``adapt=True``; ``False`` is plain replay, the paper's
behaviour). The arms act one after the other in the task's order, each
playing the active part of its trajectory at the controller rate (tool-tip
targets through inverse kinematics to the joint motors, ``physics_substeps``
physics steps per target). At each action point the arm first dwells for
``dwell_s`` so that it catches up with its target, then switches its vacuum.

Success checks (``ExecutionReport.checks``), on the simulated outcome:

- ``<arm>_grasps_<box>``: the arm still held the box when it released it;
- ``<box>_<relation>_<place box>`` (``A_on_C``, ``B_next_to_C``): the box ended
  in the demonstrated relation to its place box (:func:`lfd.geometry.relation`);
- ``<box>_in_place`` for every box no arm picks (C): moved less than 2 cm;
- ``<arm>_retreated``: holds nothing and keeps ``clearance_m`` from every box;
- ``nothing_dropped``: no box was lost between a grasp and its release, and
  every box stands upright on the table or on another box;
- ``no_collision``: no link of an arm, no suction cup and no held box touched
  an obstacle (``scene.obstacles``; always true without obstacles);
- ``within_joint_limits``: every joint target the controller sent lies inside the robot
  model's position range (a target that inverse kinematics wanted beyond it is clipped onto
  it: the arm could not follow the path there). Speeds and accelerations are the export's:
  ``stage=export`` retimes the plan to the robot's limits (:mod:`lfd.io.joint_program`);
- ``within_step_limits``: no step of the reproduction between two of its samples goes beyond the
  demonstrations' fastest over that interval, with a margin (:mod:`lfd.online.step_limits`).

With obstacles and ``avoid`` (the default), the reproduction is first bent
around them (:func:`lfd.online.detour.detour`): the tool and the carried box
keep ``clearance_m`` by geometry, the arm's links by pybullet's closest points
after inverse kinematics (:mod:`lfd_pybullet.obstacles`). When no such path
exists within ``max_deviation_m``, ``planner=auto`` (the default) plans the arm in joint
space with OMPL where the band fails (:mod:`lfd_pybullet.planner`; ``planner=ompl``: for every
arm; ``band``: never), within ``planning_time_s`` per part and with a held box within
``max_tilt_deg``. When neither finds a path, the run stops there, before anything moves:
the report fails ``no_collision`` and ``details["avoidance"]`` says why.

``preview`` runs the same simulation in its own pybullet client (DIRECT) and,
with ``render``, returns frames (F, H, W, 3) at ``fps``; ``execute`` runs in a
second client, shown in the pybullet GUI when ``gui`` is true.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from lfd.online.detour import infeasible_report
from lfd.online.executor_base import ReproducingExecutor
from lfd.online.matching import assign
from lfd.online.obstacles import check_obstacles
from lfd.online.step_limits import CHECK as STEP_CHECK
from lfd.online.step_limits import within_step_limits
from lfd.params import Interval, Options
from lfd.types import ExecutionReport, ObjectObservation, Task
from lfd_pybullet.abilities import RobotAbilities
from lfd_pybullet.avoid import PLANNERS, avoid_obstacles
from lfd_pybullet.limits import position_margins
from lfd_pybullet.obstacles import place_obstacles
from lfd_pybullet.outcome import task_outcome
from lfd_pybullet.play import ArmPlayer
from lfd_pybullet.recorder import Progress, Recorder
from lfd_pybullet.robots import ROBOTS


class PybulletExecutor(RobotAbilities, ArmPlayer, ReproducingExecutor):
    """Preview and execute a task on the simulated cell (see module docstring)."""

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        **ReproducingExecutor._parameter_constraints,  # adapt, ..., max_deviation_m: the options every executor has
        "robot": [Options(ROBOTS)],
        "gui": [bool],
        "render": [bool],
        "overlays": [bool],
        "width": [Interval(int, 16, 4096)],
        "height": [Interval(int, 16, 4096)],
        "physics_substeps": [Interval(int, 1, 20)],
        "dwell_s": [Interval(float, 0.0, None)],
        "settle_s": [Interval(float, 0.0, None)],
        "table_height": [Interval(float, 0.3, 1.5)],
        "planner": [Options(PLANNERS)],
        "planning_time_s": [Interval(float, 0.0, None, closed="neither")],
        "max_tilt_deg": [Interval(float, 0.0, 180.0)],
    }

    def __init__(
        self,
        adapt: bool = True,
        pin_action_points: bool = True,
        hold_fraction: float = 0.3,
        size_tolerance_m: float = 0.01,
        robot: str = "ur10",
        gui: bool = False,
        render: bool = True,
        overlays: bool = True,
        fps: float = 5.0,
        width: int = 640,
        height: int = 480,
        physics_substeps: int = 2,
        dwell_s: float = 0.4,
        settle_s: float = 0.5,
        clearance_m: float = 0.05,
        table_height: float = 0.75,
        avoid: bool = True,
        max_deviation_m: float = 0.3,
        planner: str = "auto",
        planning_time_s: float = 1.0,
        max_tilt_deg: float = 30.0,
    ) -> None:
        self.adapt = adapt
        self.pin_action_points = pin_action_points
        self.hold_fraction = hold_fraction
        self.size_tolerance_m = size_tolerance_m
        self.robot = robot
        self.gui = gui
        self.render = render
        self.overlays = overlays
        self.fps = fps
        self.width = width
        self.height = height
        self.physics_substeps = physics_substeps
        self.dwell_s = dwell_s
        self.settle_s = settle_s
        self.clearance_m = clearance_m
        self.table_height = table_height
        self.avoid = avoid
        self.max_deviation_m = max_deviation_m
        self.planner = planner
        self.planning_time_s = planning_time_s
        self.max_tilt_deg = max_tilt_deg

    def validate_params(self) -> None:
        """The declared constraints; and ``planner=ompl`` only with the ``ompl`` package (the ``plan`` extra)."""
        super().validate_params()
        if self.planner == "ompl":
            from lfd_pybullet.ompl_bridge import available, load

            if not available():
                load()  # says which extra to install

    # ------------------------------------------------------------------ contract
    def preview(
        self,
        task: Task,
        scene: Sequence[ObjectObservation],
        progress: Progress = None,
        obstacles: Sequence[ObjectObservation] = (),
    ) -> ExecutionReport:
        """Simulate the task on ``scene`` (with ``obstacles``) in the preview client; frames when ``render``.

        ``progress(done, total)``, if given, is called as the controller ticks (``total`` is estimated).
        """
        return self._run(self._world("preview"), task, scene, self.render, progress, tuple(obstacles))

    def execute(
        self,
        task: Task,
        scene: Sequence[ObjectObservation],
        progress: Progress = None,
        obstacles: Sequence[ObjectObservation] = (),
    ) -> ExecutionReport:
        """Perform the task on the execution client (the GUI when ``gui``) and check its success."""
        return self._run(self._world("execute"), task, scene, False, progress, tuple(obstacles))

    def close(self) -> None:
        """Disconnect the simulation clients (they are built on first use and reused)."""
        for world in getattr(self, "_worlds", {}).values():
            world.close()
        self._worlds: dict[str, Any] = {}  # mode -> World

    def workspace(self) -> dict[str, dict[str, Any]]:
        """Each arm's base and reach on the cell (:mod:`lfd_pybullet.reach`): matching refuses boxes beyond it."""
        from lfd_pybullet.layout import layout_from_params
        from lfd_pybullet.reach import workspace
        from lfd_pybullet.robots import robot_model

        model = robot_model(self.robot, type(self).__name__).name  # ur10 falls back to kuka_iiwa without its URDF
        return workspace(model, layout_from_params(None, self.table_height, owner=type(self).__name__))

    def _world(self, mode: str) -> Any:
        from lfd_pybullet.world import World, layout_from_params

        self.validate_params()
        worlds = self.__dict__.setdefault("_worlds", {})
        if mode not in worlds:
            layout = layout_from_params(None, self.table_height, owner=type(self).__name__)
            worlds[mode] = World(
                layout,
                robot=self.robot,
                gui=self.gui and mode == "execute",
                timestep=1.0 / (125.0 * self.physics_substeps),
            )
        return worlds[mode]

    # ------------------------------------------------------------------ the run
    def _run(
        self,
        world: Any,
        task: Task,
        scene: Sequence[ObjectObservation],
        render: bool,
        progress: Progress = None,
        obstacles: tuple[ObjectObservation, ...] = (),
    ) -> ExecutionReport:
        if obstacles:  # on the perceived boxes: placed in the cell, an overlapped box would be pushed away
            check_obstacles(obstacles, assign(task, list(scene), self.size_tolerance_m))
        place_obstacles(world, obstacles)
        world.reset(objects=list(scene))
        # The boxes stand on the table: their height comes from the table and their perceived size,
        # not from the camera's noisy z (the cell placed them so). x, y and yaw are the perceived ones.
        placed = world.objects()
        assignment, rep = self.reproduce_on(task, placed)
        avoidance: dict[str, Any] = {}
        self.joint_targets_: dict[str, np.ndarray] = {}  # per planned arm: (m, n) joint targets at its samples
        if obstacles and self.avoid:
            rep, avoidance, self.joint_targets_ = avoid_obstacles(self, world, task, rep, obstacles)
            world.reset(objects=list(scene))  # the kinematic checks moved the arms
            if not all(a["feasible"] for a in avoidance.values()):
                return infeasible_report(avoidance, assignment)
        start = world.object_poses()
        rec = Recorder(world, self, render, progress, self._ticks(world, rep), task)
        held_at_release: dict[int, str | None] = {}
        lost: list[str] = []
        self.last_boxes_at_turn_: dict[str, dict[str, np.ndarray]] = {}  # for joint_plan (export's checks)
        for arm in rep.arm_order:
            self.last_boxes_at_turn_[arm] = world.object_poses()
            self._play(world, rep, arm, rec, held_at_release, lost)
        for _ in range(int(round(self.settle_s / self._dt(world)))):
            world.step(self.physics_substeps)
            rec.tick()
        rec.report(done=True)
        self.last_commands_ = {arm: rec.commands.get(arm, []) for arm in rep.arm_order}  # for joint_plan
        checks, details = task_outcome(
            world, task, rep, assignment, start, held_at_release, lost, self.clearance_m, self.table_height
        )
        checks["no_collision"] = not rec.watch.collisions
        checks["within_joint_limits"], details["joint_limits"] = position_margins(world, self.last_commands_)
        checks[STEP_CHECK], details["step_limits"] = within_step_limits(task, rep)
        details.update(
            collisions=rec.watch.collisions,
            obstacle_clearance_m={arm: float(d) for arm, d in rec.watch.closest.items()},
            obstacles=[o.name for o in obstacles],
        )
        if avoidance:
            details["avoidance"] = avoidance
        details.update(
            {
                "adapted": self.adapt,
                "pinned": self.adapt and self.pin_action_points,
                "sim_time_s": float(world.time),
                "robot": world.robot.name,
                "assignment": {k: v.name for k, v in assignment.items()},
            }
        )
        result = rec.result()
        if result["frames"] is not None and self.overlays:  # the outcome is known now: draw it on every frame
            from lfd_pybullet.overlay import draw_overlays

            failed = [name for name, ok in checks.items() if not ok]
            outcome = "success" if not failed else "fails " + ", ".join(failed)
            part, parts = rec.frame_slice
            shown = list(range(part, len(result["frame_times"]), parts))
            result["frames"] = draw_overlays(
                result["frames"], result["frame_times"], rec.phases, result["arm_tracks"], outcome, not failed, shown
            )
        planned = {arm: np.asarray(rep.pose[arm], float) for arm in rep.arm_order}
        return ExecutionReport(
            success=all(checks.values()), checks=checks, details=details, planned_paths=planned, **result
        )
