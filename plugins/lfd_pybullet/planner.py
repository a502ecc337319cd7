"""Joint-space plans for the parts of an arm's path that bending the tool path cannot clear (``executor.planner``).

The learned (adapted) path is followed by inverse kinematics, as the controller would, and
checked on pybullet's meshes (:class:`~lfd_pybullet.arm_checks.ArmChecker`). Only the parts
too close to an obstacle are replaced:

- **between action points** (a carry, an approach, a retreat): an OMPL plan in joint space from
  the last clear configuration before the part to the first one after it, with the held box
  kept within ``max_tilt_deg`` of how it was grasped and the tool within ``max_deviation_m`` of
  the learned path;
- **at an action point** (a grasp or a release, with the ``hold_s`` of descent and lift around
  it), the tool's poses stay as learned and the arm's IK branch changes: the branch closest to
  the learned one that clears the part. Where the change would have to happen while a box is
  held and no plan keeps it upright, the change moves back to before that box's grasp, and the
  carry is played in the new branch.

Each plan is played over the learned part's time (a quintic law along the path,
:func:`lfd.online.joint_path.time_path`) and must stay within the joint velocity and
acceleration limits. The whole result is checked once more on the meshes, between samples too.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfd.online.joint_path import limit_ratio, tilt_deg, time_path
from lfd.online.placements import placements
from lfd.types import Reproduction, Task
from lfd_pybullet.arm_checks import ArmChecker

__all__ = ["ArmPlan", "plan_arm", "action_name"]

HOLD_S = 0.3  # the descent before and the lift after an action point that keep the learned tool poses
DEADLINE_PARTS = 5  # an arm's planning stops trying after this many planning_time_s
MAX_STRETCH = 4.0  # a planned part may take this many times as long as the learned one (within the joint limits)


@dataclass
class ArmPlan:
    """What :func:`plan_arm` made of one arm's path."""

    q: np.ndarray  # (m, n) joint targets at the reproduction's samples
    t: np.ndarray  # (m,) their times: the learned ones, later after a planned part that needs longer
    pose: np.ndarray  # (m, 7) the tip's poses there (forward kinematics)
    feasible: bool
    why: str = ""
    parts: list[tuple[int, int]] = field(default_factory=list)  # planned samples [a, b]
    planning_s: float = 0.0
    min_clearance_m: float = float("inf")
    max_deviation_m: float = 0.0
    max_tilt_deg: float = 0.0


def action_name(task: Task, arm: str, k: int) -> str:
    """The task's action of ``arm`` at sample ``k`` (``release of left_place_1``)."""
    for a in task.actions:
        if a.arm == arm and a.start <= k < max(a.stop, a.start + 1):
            return f"{a.kind} of {a.object_id}" if a.object_id else a.kind
    return f"sample {k}"


class _Arm:
    """One arm's learned path, what it holds where, and its checks."""

    def __init__(self, world: Any, task: Task, rep: Reproduction, arm: str, opts: dict[str, Any]) -> None:
        self.world, self.task, self.arm, self.opts = world, task, arm, opts
        self.check = ArmChecker(world, arm)
        self.t, self.pose = np.array(rep.t[arm], float), rep.pose[arm]  # t: planned parts may take longer
        self.lo, self.hi = rep.window[arm]
        m = len(self.t)
        self.held: list[Any] = [None] * m  # (box name, its pose, the tip pose at the grasp) per sample
        self.sizes = {o.name: o.size for o in rep.assignment.values()}
        self.grasp_of, self.release_of = np.full(m, -1), np.full(m, -1)
        for p in placements(task):
            if p.arm == arm and p.pick in rep.assignment:
                box = rep.assignment[p.pick]
                for i in range(p.grasp, p.release):
                    self.held[i] = (box.name, box.pose, self.pose[p.grasp])
                self.grasp_of[p.grasp : p.release] = p.grasp
                self.release_of[p.grasp : p.release] = p.release
        grip = np.asarray(rep.gripper[arm], bool)
        self.actions = [int(k) for k in np.flatnonzero(grip[1:] != grip[:-1])]
        dt = float(np.median(np.diff(self.t)))
        self.half = max(int(round(HOLD_S / dt)), 1)
        self.deadline = 0.0

    def zone(self, k: int) -> tuple[int, int]:
        return max(k - self.half, self.lo), min(k + 1 + self.half, self.hi - 1)

    def valid(self, held: Any, lo: int, hi: int, tilt_limit: float) -> Callable[[np.ndarray], bool]:
        clearance, dev = self.opts["clearance_m"], self.opts["max_deviation_m"]
        learned = self.pose[max(lo - self.half, 0) : hi + self.half + 1, :3]

        def ok(q: np.ndarray) -> bool:
            self.check.hold(*(held if held is not None else (None,)))
            tip = self.check.set(q)
            if held is not None and tilt_deg(tip[3:], held[2][3:])[0] > tilt_limit:
                return False
            if np.min(np.linalg.norm(learned - tip[:3], axis=1)) > dev or self.check.below_table():
                return False
            return self.check.distance(clearance) >= clearance

        return ok

    def late(self) -> bool:
        """True when the arm's planning deadline has passed (its remaining tries are skipped)."""
        return time.perf_counter() > self.deadline

    def budget(self) -> float:
        """OMPL's time for the next query: ``planning_time_s``, within what is left of the arm's deadline."""
        return float(min(self.opts["planning_time_s"], max(self.deadline - time.perf_counter(), 0.05)))

    def plan_between(self, qa: np.ndarray, qb: np.ndarray, a: int, b: int, tilt_limit: float) -> np.ndarray | None:
        """A plan from ``qa`` (at sample a) to ``qb`` (at b), timed onto the samples a..b; None if none.

        Holding a box, the tool's space first (:func:`lfd_pybullet.tool_plan.plan_tool`: it cannot
        tip), then the joints' within ``tilt_limit``; holding nothing, the other way round.
        """
        from lfd_pybullet.ompl_bridge import plan
        from lfd_pybullet.tool_plan import plan_tool

        held = self.held[a] if self.held[a] is not None and self.held[b - 1] is not None else None
        found: tuple[np.ndarray, np.ndarray | None] | None = None
        for kind in ("tool", "joints") if held is not None else ("joints", "tool"):
            if self.late():
                break
            if kind == "tool":
                found = plan_tool(self, qa, qb, a, b, held)
            else:
                valid = self.valid(held, a, b, tilt_limit)
                path = plan(qa, qb, self.check.lower, self.check.upper, valid, self.budget(), seed=a)
                found = None if path is None else (path, None)
            self.check.hold(None)
            if found is not None:
                break
        if found is None:
            return None
        path, knots = found
        times = self.t[a : b + 1]
        v, acc = self.opts["velocity"], self.opts["acceleration"]
        ratio = limit_ratio(path, float(times[-1] - times[0]), v, acc, knots)
        if ratio > MAX_STRETCH:
            self.slow = (self.t[b] - self.t[a]) * ratio
            return None
        if ratio > 1.0:  # slower than the learned part: the samples a..b spread out, the later ones wait
            extra = (ratio - 1.0) * (self.t[b] - self.t[a])
            self.t[a : b + 1] = self.t[a] + (self.t[a : b + 1] - self.t[a]) * ratio
            self.t[b + 1 :] += extra
            times = self.t[a : b + 1]
        return time_path(path, times, v, acc, knots)


def _runs(blocked: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.r_[0, blocked.astype(int), 0]))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def plan_arm(world: Any, task: Task, rep: Reproduction, arm: str, opts: dict[str, Any]) -> ArmPlan:
    """Joint targets for ``arm`` that keep ``opts["clearance_m"]`` from the world's obstacles, or why none do.

    ``opts``: ``clearance_m``, ``max_deviation_m``, ``max_tilt_deg``, ``planning_time_s``, the
    joint limits ``velocity``, ``acceleration`` ((n,) each) and the ``obstacles`` (boxes). The
    world's obstacles and boxes must be placed; the arm is moved: reset the world afterwards.
    """
    from lfd_pybullet.plan_parts import replan

    started = time.perf_counter()
    s = _Arm(world, task, rep, arm, opts)
    s.deadline = started + DEADLINE_PARTS * float(opts["planning_time_s"])
    home = np.asarray(world._home_q[arm], float)
    q = np.repeat(home[None], len(s.t), axis=0)
    q[s.lo : s.hi] = s.check.follow(s.pose[s.lo : s.hi], home)
    q[s.hi :] = q[s.hi - 1]
    clearance = opts["clearance_m"]
    d = s.check.path_distances(q, s.held, clearance + 0.02)
    blocked = d < clearance - 1e-3
    out = ArmPlan(q, s.t, s.pose.copy(), True)
    for lo, hi in _runs(blocked):
        done = replan(s, q, blocked, lo, hi)
        if isinstance(done, str):
            out.feasible, out.why = False, done
            break
        q, part = done
        out.parts.append(part)
    out.planning_s = time.perf_counter() - started
    out.q = q
    return _measure(s, out, rep.pose[arm])


def _measure(s: _Arm, out: ArmPlan, learned: np.ndarray) -> ArmPlan:
    """The plan's poses, deviation, tilt and clearance (on the meshes, with a midpoint between samples)."""
    q = out.q
    mids = np.vstack([q, (q[1:] + q[:-1]) / 2])
    held = list(s.held) + [s.held[i] for i in range(len(q) - 1)]
    clearance = s.opts["clearance_m"]
    d = s.check.path_distances(mids, held, clearance + 0.3)
    out.pose = np.array([s.check.set(row) for row in q])
    out.min_clearance_m = float(d.min())
    out.max_deviation_m = float(np.linalg.norm(out.pose[:, :3] - learned[:, :3], axis=1).max())
    tilts = [tilt_deg(out.pose[i, 3:], h[2][3:])[0] for i, h in enumerate(s.held) if h is not None]
    out.max_tilt_deg = float(max(tilts)) if tilts else 0.0
    if out.feasible and d.min() < clearance - 2e-3:
        k = int(np.argmin(d)) % len(q)
        out.feasible = False
        out.why = (
            f"the plan passes {d.min():.3f} m from the obstacles at t = {s.t[k]:.2f} s on the arm's meshes "
            f"(expected at least clearance_m = {clearance:.3f} m); raise executor.planning_time_s or move the obstacle"
        )
    return out
