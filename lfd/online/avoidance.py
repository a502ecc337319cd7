"""Obstacle avoidance (beyond the paper): the reproduction bent around boxes the demonstrations never saw.

``scene.obstacles`` lists boxes (``{name, position, size, yaw_deg}``) that stand
in the cell at run time. Before the preview, each arm's reproduction is deformed
so that the tool and the box it carries keep ``clearance_m`` from every obstacle:

- **What is kept clear.** The tool tip, the wrist above it, and, while the
  gripper holds a box, that box hanging under the tip (a 3 x 3 x 3 grid of
  points on it). Distances are signed distances to the obstacle boxes.
- **How the path bends.** An elastic-band scheme: where a sample is too close,
  it is pushed out along the obstacle's distance gradient, with the component
  along the path removed (a push along the path would only slow it down) and
  straight up when nothing else is left (over the top, as a person would). The
  pushes are spread along the path by a Gaussian of ``spread_s`` and repeated
  until every sample is clear. The result stays as close to the learned
  trajectory as the clearance allows, and smooth, since every change is a
  smoothed displacement.
- **What does not move.** The action points (grasp and release, with the
  ``hold_s`` before and after them), and the first and last samples: the
  displacement fades to zero there.
- **When it cannot.** If a sample stays too close after ``max_iter`` rounds, or
  the path would move more than ``max_deviation_m``, :func:`avoid` says so
  (:class:`Avoidance` ``.feasible`` is False, with the reason), before anything moves.

An executor with a collision model of its own (pybullet: the arm's links) adds
its distances through ``extra``: a function of the positions that returns how
far each sample is short of the clearance, and in which direction to push.

Plain numpy on :mod:`lfd.types`; the executors call it. The obstacles themselves are read and
checked in :mod:`lfd.online.obstacles`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.types import ObjectObservation

__all__ = [
    "WRIST_M",
    "signed_distance",
    "tool_points",
    "clearance",
    "Avoidance",
    "avoid",
]

#: The wrist is kept clear too: a point this far above the tool tip (the tool points down).
WRIST_M = 0.10
_GRID = np.array([[x, y, z] for x in (-0.5, 0, 0.5) for y in (-0.5, 0, 0.5) for z in (-0.5, 0, 0.5)])


def signed_distance(points: np.ndarray, box: ObjectObservation) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance of points (..., 3) to an oriented box (negative inside), and its gradient (..., 3)."""
    local = quat.rotate(quat.conjugate(box.pose[3:]), np.asarray(points, float) - box.pose[:3])
    q = np.abs(local) - 0.5 * box.size
    outside = np.maximum(q, 0.0)
    out_norm = np.linalg.norm(outside, axis=-1)
    inside = np.minimum(q.max(axis=-1), 0.0)
    dist = out_norm + inside
    grad_out = outside / np.maximum(out_norm, 1e-12)[..., None]
    grad_in = (q == q.max(axis=-1, keepdims=True)).astype(float)
    grad = np.where((out_norm > 0)[..., None], grad_out, grad_in) * np.sign(local + (local == 0))
    return dist, quat.rotate(box.pose[3:], grad)


def tool_points(pose: np.ndarray, carried: np.ndarray | None) -> np.ndarray:
    """Points (m, P, 3) kept clear per sample: the tip, the wrist and the grid of a carried box.

    ``carried`` (m, 3) is the size of the box held at each sample (zeros when none); it hangs under the tip.
    """
    tip = pose[:, :3]
    wrist = tip + np.array([0.0, 0.0, WRIST_M])
    pts = [tip[:, None], wrist[:, None]]
    if carried is not None:
        centre = tip - np.column_stack([np.zeros((len(tip), 2)), carried[:, 2] / 2])
        pts.append(centre[:, None] + _GRID[None] * carried[:, None])
    return np.concatenate(pts, axis=1)


def clearance(
    pose: np.ndarray, carried: np.ndarray | None, obstacles: Sequence[ObjectObservation]
) -> tuple[np.ndarray, np.ndarray]:
    """Per sample: the smallest signed distance (m,) to any obstacle, and its gradient (m, 3)."""
    pts = tool_points(pose, carried)
    best = np.full(len(pose), np.inf)
    grad = np.zeros((len(pose), 3))
    for box in obstacles:
        d, g = signed_distance(pts, box)
        k = np.argmin(d, axis=1)
        dk = d[np.arange(len(pose)), k]
        closer = dk < best
        best[closer] = dk[closer]
        grad[closer] = g[np.arange(len(pose)), k][closer]
    return best, grad


@dataclass
class Avoidance:
    """What :func:`avoid` did to one arm's path."""

    pose: np.ndarray
    feasible: bool
    min_clearance_m: float
    max_deviation_m: float
    iterations: int
    why: str = ""
    moved: bool = False
    details: dict[str, Any] = field(default_factory=dict)


def _smooth(x: np.ndarray, sigma: float) -> np.ndarray:
    half = max(int(3 * sigma), 1)
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / max(sigma, 1e-9)) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(x, ((half, half), (0, 0)), mode="constant")
    return np.stack([np.convolve(padded[:, d], kernel, mode="valid") for d in range(x.shape[1])], axis=1)


Extra = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def avoid(
    pose: np.ndarray,
    t: np.ndarray,
    fixed: np.ndarray,
    obstacles: Sequence[ObjectObservation],
    clearance_m: float,
    carried: np.ndarray | None = None,
    hold_s: float = 0.3,
    spread_s: float = 0.4,
    max_deviation_m: float = 0.3,
    max_iter: int = 300,
    extra: Extra | None = None,
) -> Avoidance:
    """Deform ``pose`` (m, 7) so that the tool (and a carried box) keeps ``clearance_m`` from every obstacle.

    Parameters
    ----------
    pose : ndarray, shape (m, 7)
        The arm's reproduction.
    t : ndarray, shape (m,)
        Its times, seconds.
    fixed : ndarray of bool, shape (m,)
        Samples that must not move (the action points); the first and last samples never move.
    carried : ndarray, shape (m, 3), optional
        Size of the box held at each sample (zeros when none).
    extra : callable, optional
        ``extra(positions (m, 3)) -> (shortfall (m,), direction (m, 3))``: more distances to keep
        (an executor's arm links); a positive shortfall is pushed along ``direction``.

    Returns
    -------
    Avoidance
    """
    m = len(pose)
    out = np.array(pose, float)
    if not obstacles and extra is None:
        return Avoidance(out, True, float("inf"), 0.0, 0)
    dt = float(np.median(np.diff(t))) if m > 1 else 1.0
    anchor = np.array(fixed, bool).copy()
    anchor[[0, -1]] = True
    # the weight with which a sample may move: 0 at the anchors, rising over hold_s to 1
    idx = np.flatnonzero(anchor)
    gap = np.min(np.abs(np.arange(m)[:, None] - idx[None]), axis=1) * dt
    weight = np.clip(gap / max(hold_s, 1e-9), 0.0, 1.0)
    weight = weight * weight * (3 - 2 * weight)
    sigma = max(spread_s / dt, 1.0)
    it = 0
    while it < max_iter:
        it += 1
        d, g = clearance(out, carried, obstacles)
        short = clearance_m - d
        direction = g
        if extra is not None:
            e_short, e_dir = extra(out[:, :3])
            worse = e_short > short
            short = np.where(worse, e_short, short)
            direction = np.where(worse[:, None], e_dir, direction)
        if (short <= 1e-4).all():
            break
        tangent = np.gradient(out[:, :3], axis=0)
        norm = np.linalg.norm(tangent, axis=1, keepdims=True)
        tangent = np.divide(tangent, norm, out=np.zeros_like(tangent), where=norm > 1e-9)
        push = direction - np.sum(direction * tangent, axis=1, keepdims=True) * tangent
        weak = np.linalg.norm(push, axis=1) < 0.3
        push[weak] = [0.0, 0.0, 1.0]
        push /= np.linalg.norm(push, axis=1, keepdims=True)
        need = np.maximum(short, 0.0)[:, None] * push * 1.2
        spread = _smooth(need, sigma)
        peak = np.abs(need).max()
        spread *= peak / max(np.abs(spread).max(), 1e-12)  # keep the largest push as large as needed
        out[:, :3] += weight[:, None] * spread
    d, _ = clearance(out, carried, obstacles)
    short = clearance_m - d
    if extra is not None:
        short = np.maximum(short, extra(out[:, :3])[0])
    deviation = float(np.linalg.norm(out[:, :3] - pose[:, :3], axis=1).max())
    worst = int(np.argmax(short))
    feasible, why = True, ""
    if short[worst] > 1e-3:
        feasible = False
        why = (
            f"the path stays {clearance_m - short[worst]:.3f} m from the obstacles at t = {t[worst]:.2f} s "
            f"(expected at least clearance_m = {clearance_m:.3f} m)"
            + (" next to an action point, which does not move" if weight[worst] < 0.5 else "")
        )
    elif deviation > max_deviation_m:
        feasible = False
        why = f"going around needs {deviation:.3f} m of deviation, more than max_deviation_m = {max_deviation_m:.3f} m"
    return Avoidance(
        pose=out,
        feasible=feasible,
        min_clearance_m=float(clearance_m - short.max()),
        max_deviation_m=deviation,
        iterations=it,
        why=why,
        moved=deviation > 0.0,
    )
