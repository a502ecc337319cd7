"""What the pybullet executor records while a run plays: frames, tracks, phases, commands and contacts."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from lfd.types import Task
from lfd_pybullet.obstacles import ContactWatch

__all__ = ["Recorder", "Progress"]

Progress = Callable[[int, int], None] | None


class Recorder:
    """Frames, end-effector and box tracks at ``fps`` during one run."""

    def __init__(
        self,
        world: Any,
        ex: Any,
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
