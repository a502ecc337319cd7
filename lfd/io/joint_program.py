"""The joint program that an export sends a robot: from a stated start, each arm in its turn, within the limits.

The executor's preview gives per arm the joint targets it played (``joint_plan``: 125 Hz,
the arms one after the other). :func:`build_program` turns them into the program every
robot export plays (ros2 and URScript), per arm on one clock that starts at 0:

1. the arm holds its start configuration (``export.start``, default the cell's home) until its
   turn: the first arm's turn is at 0, a later arm's when the arm before it has finished;
2. an approach from the start to the previewed plan's first point: a quintic (minimum-jerk)
   move in joint space, all joints arriving together, its duration set by the joint that needs
   longest at ``scale`` times its velocity and acceleration limits (at least
   :data:`MIN_APPROACH_S`);
3. the previewed plan itself, every one of its samples, retimed (``retime=True``) so that no
   joint exceeds ``scale`` times its velocity and acceleration limits: the path is the
   previewed one, only slower where the preview was too fast (into and out of each stop).

The plan keeps every sample where it turns a corner (:func:`build_program`'s ``knot_s``).
:func:`~lfd.io.joint_limits.check_limits` (exported here too) is the check every export runs
on what it writes: positions within the robot model's range, velocities and accelerations
(finite differences of the written points) within its limits; a program that is not is refused
with :class:`~lfd.io.joint_limits.JointLimitError`, naming the joint, the time, the value and
the limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfd.io.joint_limits import JointLimitError, JointLimits, accelerations, check_limits

__all__ = [
    "MIN_APPROACH_S",
    "JointLimits",
    "JointLimitError",
    "ArmProgram",
    "approach",
    "retime",
    "build_program",
    "check_limits",
    "resample",
    "thin",
]

#: the shortest approach (s): a controller that interpolates from where the robot stands gets this long at least
MIN_APPROACH_S = 1.0
#: how far (rad, any joint) the program's spline may stray from a sample of the previewed plan
PATH_TOLERANCE_RAD = 2e-4
_PEAK_V = 15.0 / 8.0  # a quintic's peak velocity over its mean velocity
_PEAK_A = 10.0 / np.sqrt(3.0)  # a quintic's peak acceleration, in units of distance / duration^2


@dataclass
class ArmProgram:
    """One arm's program on the common clock.

    Attributes
    ----------
    names : list of str
        The arm's joints (``left_shoulder_pan_joint``, ...).
    t : ndarray (k,)
        Seconds from the program's start; ``t[0] == 0`` is the start configuration.
    q : ndarray (k, n)
        Joint positions, rad.
    gripper : ndarray (k,) bool
    plan : ndarray (k,) int
        The previewed plan's sample at each point, -1 for the hold at the start and the approach.
    turn, reached : float
        When the arm leaves its start configuration, and when it reaches the plan's first point.
    """

    names: list[str]
    t: np.ndarray
    q: np.ndarray
    gripper: np.ndarray
    plan: np.ndarray
    turn: float
    reached: float
    extra: dict[str, Any] = field(default_factory=dict)


def approach(q0: np.ndarray, q1: np.ndarray, limits: JointLimits, scale: float, dt: float) -> np.ndarray:
    """The quintic move from ``q0`` to ``q1`` (n,) sampled every ``dt``: (m, n), ``m >= 2``, both ends included.

    Its duration is the longest any joint needs at ``scale`` times its limits (at least
    :data:`MIN_APPROACH_S`), rounded up to whole steps of ``dt``.
    """
    d = np.abs(np.asarray(q1, float) - np.asarray(q0, float))
    v, a = scale * limits.velocity, scale * limits.acceleration
    need = max(MIN_APPROACH_S, float(np.max(np.maximum(_PEAK_V * d / v, np.sqrt(_PEAK_A * d / a)))))
    steps = int(np.ceil(need / dt - 1e-9))
    s = np.linspace(0.0, 1.0, steps + 1)[:, None]
    return q0 + (q1 - q0) * (10 * s**3 - 15 * s**4 + 6 * s**5)


def retime(
    t: np.ndarray,
    q: np.ndarray,
    limits: JointLimits,
    scale: float,
    accel_scale: float | None = None,
    max_iter: int = 20_000,
) -> np.ndarray:
    """New times (k,) for the points ``q`` (k, n) sampled at ``t`` (k,): never faster, within ``scale`` x limits.

    Each segment between two samples keeps its displacement and gets a speed factor in (0, 1]:
    first the velocity limit, then, wherever a finite-difference acceleration is too large, the two
    segments around it are slowed, until none is (the plan is taken to start and end at rest).
    """
    h0 = np.diff(t)
    dq = np.diff(q, axis=0)
    v, a = scale * limits.velocity, (scale if accel_scale is None else accel_scale) * limits.acceleration
    speed = np.abs(dq) / h0[:, None]
    sigma = np.minimum(1.0, np.min(np.where(speed > 0, v / np.maximum(speed, 1e-300), np.inf), axis=1))
    # a segment at rest before and after: the plan starts and ends still
    hpad = np.r_[h0[0], h0, h0[-1]]
    dpad = np.vstack([np.zeros((1, q.shape[1])), dq / h0[:, None], np.zeros((1, q.shape[1]))])
    for _ in range(max_iter):
        s = np.r_[1.0, sigma, 1.0]
        h, w = hpad / s, dpad * s[:, None]
        ratio = np.max(np.abs(accelerations(h, w)) / a, axis=1)  # (m+1,) at the points 0..m
        bad = ratio > 1.0
        if not bad.any():
            break
        shrink = np.ones(len(s))
        f = np.where(bad, 0.98 / np.sqrt(np.maximum(ratio, 1.0)), 1.0)
        shrink[:-1] = np.minimum(shrink[:-1], f)  # the segment before each point
        shrink[1:] = np.minimum(shrink[1:], f)  # and the one after it
        sigma = sigma * shrink[1:-1]
    return np.r_[t[0], t[0] + np.cumsum(h0 / sigma)]


def build_program(
    plans: dict[str, dict[str, Any]],
    starts: dict[str, np.ndarray],
    limits: dict[str, JointLimits],
    scale: float = 0.5,
    retimed: bool = True,
    dt: float = 0.008,
    knot_s: float = 0.04,
    check_dt: tuple[float, ...] = (),
) -> dict[str, ArmProgram]:
    """The program of every arm (see the module docstring), the arms in the order of ``plans``.

    Parameters
    ----------
    plans : dict of arm to dict
        An executor's ``joint_plan``: per arm ``names``, ``t`` (k,) s, ``q`` (k, n) rad, ``gripper`` (k,).
    starts : dict of arm to ndarray (n,)
        Where each arm stands when the program starts.
    scale : float
        The fraction of the velocity and acceleration limits that the approach and the retiming plan at.
    retimed : bool
        Retime the plan to the limits; False keeps the preview's own timing (and may then be refused).
    dt : float
        The time step of the hold and the approach.
    knot_s : float
        The plan's samples kept as the program's points: one every ``knot_s`` of the preview's time,
        the two around every gripper switch (where the arm stops), and those where a spline through
        the others would stray more than :data:`PATH_TOLERANCE_RAD` (the plan's corners). The
        preview's targets follow the learned trajectory's 400 samples in straight pieces, each
        joint by a small corner every few ticks: at every tick, finite-difference accelerations
        would see each corner as a jolt.
    check_dt : tuple of float
        The rates (s) the program will be resampled at (:func:`resample`): where the spline there
        would exceed an acceleration limit, the plan is retimed at a lower acceleration.
    """
    accel_scale = scale
    for _ in range(8):  # the spline at the controller's rate may corner harder than the points: plan lower then
        out = _build(plans, starts, limits, scale, accel_scale, retimed, dt, knot_s)
        if not retimed or not check_dt:
            return out
        worst = max(_peak_acceleration(p, limits[arm], step) for arm, p in out.items() for step in check_dt)
        if worst <= 0.98:
            return out
        accel_scale *= 0.95 / worst
    return out


def _peak_acceleration(program: ArmProgram, limits: JointLimits, dt: float) -> float:
    """The largest share of an acceleration limit that ``program`` resampled every ``dt`` uses."""
    t, q, _ = resample(program, dt)
    t, q = np.r_[0.0, t], np.vstack([program.q[:1], q])
    h = np.diff(t)
    return float(np.max(np.abs(accelerations(h, np.diff(q, axis=0) / h[:, None])) / limits.acceleration))


def _build(
    plans: dict[str, dict[str, Any]],
    starts: dict[str, np.ndarray],
    limits: dict[str, JointLimits],
    scale: float,
    accel_scale: float,
    retimed: bool,
    dt: float,
    knot_s: float,
) -> dict[str, ArmProgram]:
    out: dict[str, ArmProgram] = {}
    clock = 0.0
    for arm, plan in plans.items():
        t, q = np.asarray(plan["t"], float), np.asarray(plan["q"], float)
        grip = np.asarray(plan["gripper"], bool)
        keep = _knots(t, q, grip, knot_s) if retimed else np.arange(len(t))
        t, q, grip, kept = t[keep], q[keep], grip[keep], keep
        start = np.asarray(starts[arm], float)
        move = approach(start, q[0], limits[arm], scale, dt)
        times = retime(t, q, limits[arm], scale, accel_scale) if retimed else t.copy()
        turn = clock
        hold = np.arange(0.0, turn - dt / 2, dt) if turn > 0 else np.zeros(0)
        reached = turn + dt * (len(move) - 1)
        t_all = np.r_[hold, turn + dt * np.arange(len(move)), reached + (times[1:] - times[0])]
        q_all = np.vstack([np.repeat(start[None], len(hold), axis=0), move, q[1:]])
        g_all = np.r_[np.zeros(len(hold) + len(move), bool), grip[1:]]
        g_all[len(hold) + len(move) - 1] = grip[0]
        idx = np.r_[np.full(len(hold) + len(move) - 1, -1), kept]
        out[arm] = ArmProgram(list(plan["names"]), t_all, q_all, g_all, idx, turn, reached)
        clock = float(t_all[-1])
    return out


def _knots(t: np.ndarray, q: np.ndarray, grip: np.ndarray, knot_s: float) -> np.ndarray:
    """The indices of the plan's samples kept as points (see :func:`build_program`).

    One every ``knot_s``, the two around every gripper switch and the ends; then, where a cubic
    spline through them strays more than :data:`PATH_TOLERANCE_RAD` from a dropped sample (a
    corner of the plan), the farthest sample there too, until none does.
    """
    from scipy.interpolate import CubicSpline

    step = max(int(round(knot_s / float(np.median(np.diff(t))))), 1) if len(t) > 1 else 1
    switches = np.flatnonzero(grip[1:] != grip[:-1])
    keep = np.unique(np.clip(np.r_[np.arange(0, len(t), step), switches, switches + 1, len(t) - 1], 0, len(t) - 1))
    for _ in range(50):
        if len(keep) < 3:
            return keep
        dev = np.max(np.abs(CubicSpline(t[keep], q[keep], axis=0, bc_type="clamped")(t) - q), axis=1)
        gap = np.searchsorted(keep, np.arange(len(t)))  # the gap between knots each sample lies in
        bad = dev > PATH_TOLERANCE_RAD
        if not bad.any():
            break
        worst = [int(np.flatnonzero(bad & (gap == g))[np.argmax(dev[bad & (gap == g)])]) for g in np.unique(gap[bad])]
        keep = np.unique(np.r_[keep, worst])
    return keep


def resample(program: ArmProgram, dt: float, end: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The program at a fixed rate: times ``dt, 2 dt, ...`` up to its end (or ``end``), positions, gripper.

    Positions follow a cubic spline through every point (C2: no step in the acceleration at a
    point, as linear interpolation would make at a fine rate); the gripper switches at the first
    sample at or after its switch time. The start (t = 0) is not a sample.
    """
    from scipy.interpolate import CubicSpline

    last = float(program.t[-1]) if end is None else float(end)
    n = int(np.floor(last / dt + 1e-9))
    times = dt * np.arange(1, n + 1)
    if times.size == 0 or times[-1] < last - 1e-9:
        times = np.r_[times, times[-1] + dt if times.size else dt]
    spline = CubicSpline(program.t, program.q, axis=0, bc_type="clamped")
    q = spline(np.minimum(times, program.t[-1]))
    idx = np.clip(np.searchsorted(program.t, times + 1e-9, side="right") - 1, 0, len(program.t) - 1)
    return times, q, program.gripper[idx]


def thin(t: np.ndarray, rate_hz: float, keep: np.ndarray | None = None) -> np.ndarray:
    """Indices of the points kept at about ``rate_hz`` (the first at or after each 1/rate_hz, the last, ``keep``)."""
    grid = np.arange(0.0, float(t[-1]) + 1e-9, 1.0 / rate_hz)
    idx = np.searchsorted(t, grid - 1e-9)
    extra = np.zeros(0, int) if keep is None else np.asarray(keep, int)
    return np.unique(np.r_[idx[idx < len(t)], len(t) - 1, extra])
