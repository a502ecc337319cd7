"""How the pybullet executor plays one arm's part: the controller's ticks along its window, dwells, the vacuum.

Tool-tip targets go through inverse kinematics to the joint motors at the controller rate
(``physics_substeps`` physics steps per target); an arm with a joint plan
(:mod:`lfd_pybullet.avoid`) plays its joint targets instead, linear between the samples. At each
action point the arm first dwells for ``dwell_s`` so that it catches up with its target, then
switches its vacuum. A mixin of :class:`lfd_pybullet.executor.PybulletExecutor`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.types import Reproduction
from lfd_pybullet.recorder import Recorder

__all__ = ["ArmPlayer"]


class ArmPlayer:
    """Plays the arms' windows of a reproduction on the cell (see module docstring)."""

    physics_substeps: int
    dwell_s: float
    settle_s: float
    joint_targets_: dict[str, np.ndarray]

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
        rec: Recorder,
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
        planned = self.joint_targets_.get(arm)
        if planned is not None:  # a joint plan: its targets, linear between the samples, with no IK
            targets = (1 - s) * planned[i] + s * planned[j]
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

    def _drive(self, world: Any, arm: str, target: np.ndarray, rec: Recorder) -> None:
        """One controller tick: the tool-tip target (7,) through IK to the joint motors, or joint targets (n,)."""
        if arm not in self.joint_targets_:
            q = world.set_ee_target(arm, target)
        else:
            q = np.asarray(target, float)
            world.set_joint_targets(arm, q)
        world.step(self.physics_substeps)
        rec.command(arm, float(world.time), q, world.gripper(arm))
