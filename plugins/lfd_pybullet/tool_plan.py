"""A plan in the tool's space: OMPL over the tip's position (and the progress of its turn), the arm by IK.

While the gripper holds a box, a joint-space planner rarely samples a configuration that keeps the
box upright (the wrist's three joints must agree), so a plan between two configurations of one IK
branch is searched where the box cannot tip: the state is the tip's position ``(x, y, z)`` and
``s`` in [0, 1], the share of the turn from the start's tool orientation to the goal's; inverse
kinematics from the start's configuration gives the arm, whose links and held box are checked
against the obstacles. The path is then followed by inverse kinematics every centimetre, each
configuration from the one before, and must end in the goal's configuration.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from lfd import quaternion as quat

__all__ = ["plan_tool"]

_STEP_M = 0.01  # the followed path's spacing
_SAME_BRANCH_RAD = 0.1  # how close the followed path must end to the goal's configuration


def _pose(start: np.ndarray, goal: np.ndarray, x: np.ndarray) -> np.ndarray:
    turn = goal[3:] if float(np.dot(goal[3:], start[3:])) >= 0 else -goal[3:]  # the shorter way round
    q = quat.normalize((1 - x[3]) * start[3:] + x[3] * turn)
    return np.concatenate([x[:3], q])


def plan_tool(
    s: Any, qa: np.ndarray, qb: np.ndarray, a: int, b: int, held: Any
) -> tuple[np.ndarray, np.ndarray] | None:
    """Joint waypoints (k, n) from ``qa`` to ``qb`` by a plan of the tool, and the indices of its corners; or None.

    ``s`` is the planner's arm state (:class:`lfd_pybullet.planner._Arm`), ``a`` and ``b`` the samples of
    ``qa`` and ``qb``, ``held`` what is held between them (as in ``s.held``).
    """
    from lfd_pybullet.ompl_bridge import plan

    check, opts = s.check, s.opts
    check.hold(*(held if held is not None else (None,)))
    start, goal = check.set(qa), check.set(qb)
    learned = s.pose[a : b + 1, :3]
    dev, clearance = opts["max_deviation_m"], opts["clearance_m"]
    lower = np.r_[learned.min(axis=0) - dev, 0.0]
    upper = np.r_[learned.max(axis=0) + dev, 1.0]

    def valid(x: np.ndarray) -> bool:
        if np.min(np.linalg.norm(learned - x[:3], axis=1)) > dev:
            return False
        pose = _pose(start, goal, x)
        q = check.ik(pose, qa, rounds=3)
        err, ang = check.pose_error(q, pose)  # also sets the arm (and the held box) there
        if err > 3e-3 or ang > 2.0 or check.below_table():
            return False
        return bool(check.distance(clearance) >= clearance)

    budget = s.budget()
    path = plan(np.r_[start[:3], 0.0], np.r_[goal[:3], 1.0], lower, upper, valid, budget, seed=a + 7)
    if path is None:
        check.hold(None)
        return None
    dense, knots = [path[0]], [0]
    for x0, x1 in itertools.pairwise(path):
        n = max(int(np.ceil(np.linalg.norm(x1[:3] - x0[:3]) / _STEP_M)), 1)
        dense += [x0 + (x1 - x0) * (i / n) for i in range(1, n + 1)]
        knots.append(len(dense) - 1)
    q, out = np.asarray(qa, float), []
    for x in dense:
        q = check.ik(_pose(start, goal, x), q, rounds=2)
        out.append(q)
    check.hold(None)
    joints = np.array(out)
    if np.max(np.abs(joints[-1] - qb)) > _SAME_BRANCH_RAD:
        return None
    joints[0], joints[-1] = qa, qb
    return joints, np.array(knots)
