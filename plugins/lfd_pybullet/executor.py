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
exists within ``max_deviation_m``, the run stops there, before anything moves:
the report fails ``no_collision`` and ``details["avoidance"]`` says why.

``preview`` runs the same simulation in its own pybullet client (DIRECT) and,
with ``render``, returns frames (F, H, W, 3) at ``fps``; ``execute`` runs in a
second client, shown in the pybullet GUI when ``gui`` is true.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from lfd import geometry as geo
from lfd import quaternion as quat
from lfd.online.detour import avoidance_record, detour, infeasible_report
from lfd.online.matching import assign
from lfd.online.obstacles import check_obstacles
from lfd.online.placements import placements
from lfd.online.reproduction import reproduce
from lfd.online.step_limits import CHECK as STEP_CHECK
from lfd.online.step_limits import within_step_limits
from lfd.params import Interval, Options
from lfd.stages import Executor
from lfd.types import ExecutionReport, ObjectObservation, Reproduction, Task
from lfd_pybullet.limits import position_margins
from lfd_pybullet.obstacles import ContactWatch, link_shortfall, place_obstacles
from lfd_pybullet.robots import ROBOTS

Progress = Callable[[int, int], None] | None

IN_PLACE_M = 0.02
UPRIGHT_DEG = 15.0


class PybulletExecutor(Executor):
    """Preview and execute a task on the simulated cell (see module docstring)."""

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "adapt": [bool],
        "pin_action_points": [bool],
        "hold_fraction": [Interval(float, 0.0, 0.5)],
        "size_tolerance_m": [Interval(float, 0.0, None, closed="neither")],
        "robot": [Options(ROBOTS)],
        "gui": [bool],
        "render": [bool],
        "overlays": [bool],
        "fps": [Interval(float, 0.0, None, closed="neither")],
        "width": [Interval(int, 16, 4096)],
        "height": [Interval(int, 16, 4096)],
        "physics_substeps": [Interval(int, 1, 20)],
        "dwell_s": [Interval(float, 0.0, None)],
        "settle_s": [Interval(float, 0.0, None)],
        "clearance_m": [Interval(float, 0.0, None)],
        "table_height": [Interval(float, 0.3, 1.5)],
        "avoid": [bool],
        "max_deviation_m": [Interval(float, 0.0, None, closed="neither")],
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

    def close(self) -> None:
        """Disconnect the simulation clients (they are built on first use and reused)."""
        for world in getattr(self, "_worlds", {}).values():
            world.close()
        self._worlds: dict[str, Any] = {}  # mode -> World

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
        assignment = assign(task, placed, self.size_tolerance_m)
        rep = reproduce(
            task, assignment, adapt=self.adapt, hold_fraction=self.hold_fraction, pin=self.pin_action_points
        )
        avoidance: dict[str, Any] = {}
        if obstacles and self.avoid:
            rep, avoidance = self._detour(world, task, rep, obstacles)
            world.reset(objects=list(scene))  # the kinematic checks moved the arms
            if not all(a["feasible"] for a in avoidance.values()):
                return infeasible_report(avoidance, assignment)
        start = world.object_poses()
        rec = _Recorder(world, self, render, progress, self._ticks(world, rep), task)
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
        checks, details = self._checks(world, task, rep, assignment, start, held_at_release, lost)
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

    def _detour(
        self, world: Any, task: Task, rep: Reproduction, obstacles: tuple[ObjectObservation, ...]
    ) -> tuple[Reproduction, dict[str, Any]]:
        """The reproduction bent around the obstacles (tool, carried box and the arm's links); what was done per arm."""

        def links(arm: str) -> Any:
            return link_shortfall(world, arm, rep.pose[arm][:, 3:], self.clearance_m)

        bent, done = detour(
            task, rep, obstacles, self.clearance_m, extra=links, max_deviation_m=self.max_deviation_m, max_iter=100
        )
        return bent, avoidance_record(rep, done)

    def _dt(self, world: Any) -> float:
        return self.physics_substeps * world.timestep

    def _ticks(self, world: Any, rep: Reproduction) -> int:
        """About how many controller ticks a run takes (for progress): each arm's window, dwells, settling."""
        dt, dwell = self._dt(world), int(round(self.dwell_s / self._dt(world)))
        total = int(round(self.settle_s / dt))
        for arm in rep.arm_order:
            lo, hi = rep.window[arm]
            switches = int(np.count_nonzero(np.diff(np.asarray(rep.gripper[arm][lo:hi], dtype=int))))
            total += int((rep.t[arm][hi - 1] - rep.t[arm][lo]) / dt) + 1 + dwell * (3 + switches)
        return max(total, 1)

    def _play(
        self,
        world: Any,
        rep: Reproduction,
        arm: str,
        rec: _Recorder,
        held_at_release: dict[int, str | None],
        lost: list[str],
    ) -> None:
        """Drive ``arm`` along its active window at the controller rate, switching the vacuum on the way."""
        lo, hi = rep.window[arm]
        t, pose, grip = rep.t[arm], rep.pose[arm], rep.gripper[arm]
        ticks = np.arange(t[lo], t[hi - 1] + 1e-9, self._dt(world))
        i = np.clip(np.searchsorted(t, ticks, side="right") - 1, lo, hi - 1)
        j = np.minimum(i + 1, hi - 1)
        s = np.clip((ticks - t[i]) / np.maximum(t[j] - t[i], 1e-12), 0.0, 1.0)[:, None]
        q1 = pose[j, 3:] * np.sign(np.sum(pose[i, 3:] * pose[j, 3:], axis=1))[:, None]
        targets = np.hstack([(1 - s) * pose[i, :3] + s * pose[j, :3], quat.normalize((1 - s) * pose[i, 3:] + s * q1)])
        dwell = int(round(self.dwell_s / self._dt(world)))
        # Glide from home onto the trajectory's first pose (they differ by the teachers' scatter).
        rec.at[arm] = "to the start"
        for _ in range(dwell):
            self._drive(world, arm, targets[0], rec)
            rec.tick()
        state, holding = False, None
        for k, target in enumerate(targets):
            rec.at[arm] = int(i[k])
            want = bool(grip[i[k]])
            if want != state:
                for _ in range(dwell):
                    self._drive(world, arm, target, rec)
                    rec.tick()
                if not want:
                    held_at_release[int(i[k])] = world.held(arm)
                world.set_gripper(arm, want)
                state = want
            self._drive(world, arm, target, rec)
            rec.tick()
            now = world.held(arm)
            if state and holding is not None and now is None:
                lost.append(holding)  # the box came off between grasp and release
            holding = now if state else None
        for _ in range(dwell):
            self._drive(world, arm, targets[-1], rec)
            rec.tick()
        rec.at[arm] = "done"

    def _drive(self, world: Any, arm: str, target: np.ndarray, rec: _Recorder) -> None:
        """One controller tick: the tool-tip target through IK to the joint motors; the command is recorded."""
        q = world.set_ee_target(arm, target)
        world.step(self.physics_substeps)
        rec.command(arm, float(world.time), q, world.gripper(arm))

    def _checks(
        self,
        world: Any,
        task: Task,
        rep: Reproduction,
        assignment: dict,
        start: dict,
        held_at_release: dict,
        lost: list[str],
    ) -> tuple[dict[str, bool], dict[str, Any]]:
        final = {o.name: o for o in world.objects()}
        checks: dict[str, bool] = {}
        details: dict[str, Any] = {}
        picked = set()
        for p in placements(task):
            box, base = assignment[p.pick].name, assignment[p.place].name
            picked.add(box)
            checks[f"{p.arm}_grasps_{box}"] = held_at_release.get(p.release) == box
            rel = geo.relation(final[box], final[base])
            checks[f"{box}_{p.relation}_{base}"] = rel == p.relation
            err = geo.relative(geo.flat_pose(final[base].pose), final[box].pose)[:3] - p.offset[:3]
            details[f"{box}_relation"] = rel
            details[f"{box}_place_error_m"] = float(np.linalg.norm(err))
        for name in final:
            if name not in picked:
                shift = float(np.linalg.norm(final[name].pose[:2] - start[name][:2]))
                checks[f"{name}_in_place"] = shift < IN_PLACE_M
                details[f"{name}_shift_m"] = shift
        for arm in rep.arm_order:
            tip = world.ee_pose(arm)[:3]
            gap = min(float(geo.point_box_distance(tip, o)) for o in final.values())
            checks[f"{arm}_retreated"] = world.held(arm) is None and gap >= self.clearance_m
            details[f"{arm}_clearance_m"] = gap
        z = np.array([0.0, 0.0, 1.0])
        tilt = {
            n: float(np.degrees(np.arccos(np.clip(quat.rotate(o.pose[3:], z)[2], -1, 1)))) for n, o in final.items()
        }
        low = {n: float(o.pose[2] - o.size[2] / 2 - self.table_height) for n, o in final.items()}
        fallen = [n for n in final if tilt[n] > UPRIGHT_DEG or low[n] < -0.01]
        checks["nothing_dropped"] = not lost and not fallen
        details.update({"lost": sorted(set(lost)), "fallen": fallen, "tilt_deg": tilt})
        return checks, details


class _Recorder:
    """Frames, end-effector and box tracks at ``fps`` during one run."""

    def __init__(
        self,
        world: Any,
        ex: PybulletExecutor,
        render: bool,
        progress: Progress = None,
        total: int = 1,
        task: Task | None = None,
    ) -> None:
        self.world, self.render, self.size = world, render, (ex.width, ex.height)
        self.progress, self.total = progress, total
        self.every = max(1, int(round(1.0 / (ex.fps * ex.physics_substeps * world.timestep))))
        self.count = 0
        self.times: list[float] = []
        self.frames: list[np.ndarray] = []
        self.arms: dict[str, list[np.ndarray]] = {}
        self.boxes: dict[str, list[np.ndarray]] = {}
        self.links: dict[str, list[np.ndarray]] = {}
        self.task = task
        # (k, n): render only frames k, k + n, ... (lfd.app.figures.preview_video renders the frames in n processes)
        self.frame_slice: tuple[int, int] = getattr(ex, "frame_slice_", (0, 1))
        self.at: dict[str, int | str] = {}  # per arm: its trajectory sample now, or "waiting" / "done"
        self.phases: list[dict[str, str]] = []  # per recorded frame: each arm's phase
        self.watch = ContactWatch(world)
        self.commands: dict[str, list[tuple[float, np.ndarray, bool]]] = {}

    def command(self, arm: str, t: float, q: np.ndarray, gripper: bool) -> None:
        """What the controller sent at one tick: joint targets (n_joints,) and the vacuum."""
        self.commands.setdefault(arm, []).append((t, np.asarray(q, float), bool(gripper)))

    def tick(self) -> None:
        self.watch.tick()
        if self.count % self.every == 0:
            w = self.world
            self.times.append(float(w.time))
            for arm in ("left", "right"):
                self.arms.setdefault(arm, []).append(w.ee_pose(arm))
                for link, pose in w.link_frames(arm).items():
                    self.links.setdefault(link, []).append(pose)
            for name, pose in w.object_poses().items():
                self.boxes.setdefault(name, []).append(pose)
            if self.render:
                part, parts = self.frame_slice
                if (len(self.times) - 1) % parts == part:  # this process's share of the frames
                    self.frames.append(w.render(*self.size))
            self.phases.append({arm: self.phase(arm) for arm in ("left", "right")})
        self.count += 1
        if self.progress is not None and self.count % 50 == 0:
            self.report()

    def phase(self, arm: str) -> str:
        """The action ``arm`` is in (grasp A, carry A, ...), from the task's actions and the sample it is at."""
        at = self.at.get(arm, "waiting")
        if isinstance(at, str) or self.task is None:
            return str(at)
        for action in self.task.actions:
            if action.arm == arm and action.start <= at < max(action.stop, action.start + 1):
                return f"{action.kind} {action.object_id or ''}".strip()
        return "moving"

    def report(self, done: bool = False) -> None:
        """Tell ``progress`` how far the run is (at most ``total - 1`` ticks until it is ``done``)."""
        if self.progress is not None:
            self.progress(self.total if done else min(self.count, self.total - 1), self.total)

    def result(self) -> dict[str, Any]:
        return {
            "frames": np.stack(self.frames) if self.frames else None,
            "frame_times": np.array(self.times),
            "arm_tracks": {k: np.array(v) for k, v in self.arms.items()},
            "object_tracks": {k: np.array(v) for k, v in self.boxes.items()},
            "link_tracks": {k: np.array(v) for k, v in self.links.items()},
            "link_parents": {k: v for arm in ("left", "right") for k, v in self.world.link_parents(arm).items()},
            "robot_description": self.world.robot_description(),
            "phases": list(self.phases),
        }
