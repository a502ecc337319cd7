"""The ``sim`` source: simulated kinesthetic teaching of the paper's assembly task.

``n_teachers`` simulated teachers (:mod:`lfd_pybullet.teacher`) each perform the
whole task once on the simulated cell (:mod:`lfd_pybullet.world`): the left arm
picks A and places it on C, moves away; then the right arm picks B and places it
next to C, moves away (paper actions 1-6). The teacher's hand moves the
end-effector target; the arm follows through inverse kinematics and physically
stepped joint motors. What is recorded is what the robot's own sensors give, at
``rate_hz``: the tool-tip pose from forward kinematics, the joint angles and the
vacuum status, for both arms over the whole session, plus the objects as the
camera perceives them at the start.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from lfd.checks import check_recordings
from lfd.params import Interval, Options
from lfd.quaternion import make_continuous, to_hemisphere
from lfd.stages import Source
from lfd.types import ARMS, ArmStream, Recording
from lfd_pybullet.camera import check_camera
from lfd_pybullet.layout import DEFAULT_TABLE_HEIGHT, goal_poses, layout_from_params, perceive
from lfd_pybullet.robots import ROBOTS

#: Which arm moves which box (paper actions 1-3 and 4-6), in this order.
TASK = (("left", "A"), ("right", "B"))


class SimSource(Source):
    """Simulated teachers demonstrating the assembly on a pybullet dual-arm robot.

    Parameters
    ----------
    n_teachers : int
        How many teachers; each performs the task once.
    rate_hz : float
        Recording rate (125 Hz: the UR controller's rate).
    robot : {"ur10", "ur5", "kuka_iiwa"}
        Arm model. ``ur10`` is the paper's arm (URDF from ``example-robot-data``); it falls
        back to ``kuka_iiwa`` with a warning when that package is missing.
    gui : bool
        Show the pybullet GUI (needs a display; runs in real time). Default DIRECT (headless).
    mistake_probability : float
        Chance that a teacher makes one mistake (detour, regrasp, overshoot or jerky).
    perception_noise_m, perception_noise_deg : float
        Camera noise (standard deviations) on the perceived object positions/sizes and orientations.
    physics_substeps : int
        Physics steps per recorded sample (2 at 125 Hz: 250 Hz physics).
    seed : int
        Seeds everything; teacher ``k`` draws from ``(seed, start + k)``.
    objects : dict, optional
        The boxes ``{name: {size, position, yaw_deg, mass}}``; None = the default A, B, C
        (see :data:`lfd_pybullet.layout.DEFAULT_OBJECTS`).
    table_height : float
        Height of the table top (m).
    perception : dict, optional
        The configured perception (``${perception}``): ``truth`` (or None) records the true boxes with the
        noise above; ``rgbd`` records the boxes it finds in the simulated depth camera's view at the start
        of each recording, as the paper's data acquisition does (one stage for all: stable names).
    camera : dict, optional
        The depth camera (``${camera}``, :mod:`lfd_pybullet.camera`).
    """

    live: ClassVar[bool] = True
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_teachers": [Interval(int, 1, None)],
        "rate_hz": [Interval(float, 10, 1000)],
        "robot": [Options(ROBOTS)],
        "gui": [bool],
        "mistake_probability": [Interval(float, 0, 1)],
        "perception_noise_m": [Interval(float, 0, 0.1)],
        "perception_noise_deg": [Interval(float, 0, 45)],
        "physics_substeps": [Interval(int, 1, 20)],
        "seed": [Interval(int, 0, None)],
        "objects": [dict, None],
        "table_height": [Interval(float, 0.3, 1.5)],
        "perception": [dict, None],
        "camera": [dict, None],
    }

    def __init__(
        self,
        n_teachers: int = 5,
        rate_hz: float = 125.0,
        robot: str = "ur10",
        gui: bool = False,
        mistake_probability: float = 0.3,
        perception_noise_m: float = 0.002,
        perception_noise_deg: float = 1.0,
        physics_substeps: int = 2,
        seed: int = 0,
        objects: dict | None = None,
        table_height: float = DEFAULT_TABLE_HEIGHT,
        perception: dict | None = None,
        camera: dict | None = None,
    ) -> None:
        self.n_teachers = n_teachers
        self.rate_hz = rate_hz
        self.robot = robot
        self.gui = gui
        self.mistake_probability = mistake_probability
        self.perception_noise_m = perception_noise_m
        self.perception_noise_deg = perception_noise_deg
        self.physics_substeps = physics_substeps
        self.seed = seed
        self.objects = objects
        self.table_height = table_height
        self.perception = perception
        self.camera = camera

    def validate_params(self) -> None:
        """The declared constraints, and the camera's settings (``camera.*``) when built, not at the first frame."""
        super().validate_params()
        check_camera(self)

    def load(
        self, *, seed: int | None = None, start: int = 0, progress: Callable[[int, int], None] | None = None
    ) -> list[Recording]:
        """Record ``n_teachers`` new demonstrations, teachers ``start`` .. ``start + n_teachers - 1``.

        Parameters
        ----------
        seed : int, optional
            Overrides the ``seed`` parameter.
        start : int
            How many recordings the store already holds: new teachers are numbered after them
            and draw fresh randomness.
        progress : callable(done, total), optional
            Called after each teacher (about 2 s each).
        """
        from lfd_pybullet.world import World  # pybullet loads here, not at registration

        self.validate_params()
        seed = self.seed if seed is None else int(seed)
        layout = layout_from_params(self.objects, self.table_height, owner=type(self).__name__)
        self._eyes = None
        if self.perception is not None:
            from lfd.plugins import create

            params = dict(self.perception)
            stage = create("perception", str(params.pop("name", "truth")), **params)
            self._eyes = stage if getattr(stage, "needs_cloud", False) else None
        world = World(layout, robot=self.robot, gui=self.gui, timestep=1.0 / (self.rate_hz * self.physics_substeps))
        try:
            recordings = []
            for k in range(self.n_teachers):
                recordings.append(self._record(world, seed, start + k))
                if progress is not None:
                    progress(k + 1, self.n_teachers)
        finally:
            world.close()
        check_recordings(recordings)
        return recordings

    def _record(self, world: Any, seed: int, index: int) -> Recording:
        """One teacher performs the whole task; returns what the robot recorded."""
        from lfd_pybullet.teacher import arm_path, retime, sample_style

        rng = np.random.default_rng([seed, index])
        style = sample_style(rng, self.mistake_probability)
        world.reset()
        if getattr(self, "_eyes", None) is not None:
            from lfd_pybullet.scene import perceive_layout

            camera_rng = np.random.default_rng([seed, index, 2])  # the teacher's own draws stay as they are
            found, _ = perceive_layout(
                world.objects(), world.layout, None, self.camera, camera_rng, type(self).__name__, stage=self._eyes
            )
            seen = found if found is not None else ()
        else:
            seen = perceive(world.objects(), rng, self.perception_noise_m, self.perception_noise_deg)
        layout, poses = world.layout, world.object_poses()
        goals = goal_poses(layout, poses)
        # the hand plans of both arms, played one after the other (one teacher, two arms)
        plans = []
        for arm, box in TASK:
            path, events, noisy = arm_path(
                style, arm, world.home_pose(arm), poses[box], layout.box(box).size, goals[box], rng
            )
            plans.append((arm, *retime(path, events, noisy, style, self.rate_hz, rng)))
        n = sum(len(pose) for _, pose, _ in plans)
        log = {arm: (np.empty((n, 7)), np.empty((n, world.n_joints)), np.zeros(n, bool)) for arm in ARMS}
        grasped: dict[str, list[str | None]] = {arm: [] for arm in ARMS}
        i = 0
        recorded_at_ns = time.time_ns()  # the wall clock at t = 0: the recordings store dates the file by it
        for arm, hand, grip in plans:
            for pose, on in zip(hand, grip):
                world.set_ee_target(arm, pose)
                if on != world.gripper(arm):
                    world.set_gripper(arm, bool(on))
                    if on:
                        grasped[arm].append(world.held(arm))
                world.step(self.physics_substeps)
                for a in ARMS:
                    log[a][0][i] = world.ee_pose(a)
                    log[a][1][i] = world.joints(a)
                    log[a][2][i] = world.gripper(a)
                i += 1
        world.step(int(0.3 * self.rate_hz) * self.physics_substeps)  # let the last release settle
        t = np.arange(n) / self.rate_hz
        arms = {}
        for arm in ARMS:
            pose, joints, status = log[arm]
            q = make_continuous(pose[:, 3:])
            pose[:, 3:] = to_hemisphere(q, world.home_pose(arm)[3:])
            arms[arm] = ArmStream(t=t, pose=pose, gripper=status, joints=joints)
        checks, details = world.checks()
        meta = {
            "source": "sim",
            "seed": seed,
            "teacher_index": index,
            "robot": world.robot.name,
            "rate_hz": float(self.rate_hz),
            "mistake": style.mistake,
            "mistake_arm": style.mistake_arm,
            "style": style.to_meta(),
            "grasped": grasped,
            "checks": checks,
            "check_details": details,
            "final_objects": {k: v.tolist() for k, v in world.object_poses().items()},
            "joint_names": {arm: world.joint_names(arm) for arm in ARMS},  # the joints' columns, as in the URDF
            "recorded_at_ns": recorded_at_ns,
        }
        return Recording(
            arms=arms,
            objects=seen,
            teacher=f"teacher-{index}",
            name=f"sim-teacher-{index}",
            meta=meta,
            robot_description=world.robot_description(),  # the recordings store shows the robot in Foxglove too
        )
