"""Simulated human teachers: where each one's hand pulls the robot's end-effector.

A teacher guides one arm through pick, carry, place and retreat (paper actions 1-3 or 4-6).
The hand path (:func:`arm_path`) is a chain of moves, each a minimum-jerk profile along a
polyline of key poses (so a via-point is passed, not stopped at), rounded by a short Gaussian
blur. Each teacher has a personal seeded style (:class:`TeacherStyle`, in
:mod:`lfd_pybullet.teacher_style`): a smooth random re-timing (so recordings differ in length),
approach and lift heights, a via-point offset, a carrying orientation, hand tremor (band-limited
noise, :func:`retime` in :mod:`lfd_pybullet.teacher_timing`) and hesitations (pauses). A teacher
may make one mistake on one arm: ``detour``, ``regrasp``, ``overshoot`` or ``jerky``. Pure
numpy: the simulated arm follows the hand in :mod:`lfd_pybullet.source`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lfd.quaternion import from_axis_angle, multiply, normalize
from lfd_pybullet.teacher_style import MISTAKES, STYLE, TeacherStyle, sample_style
from lfd_pybullet.teacher_timing import NOMINAL_HZ, retime

__all__ = ["MISTAKES", "STYLE", "TeacherStyle", "sample_style", "arm_path", "retime"]

_SPEED_MPS = 0.3  # mean hand speed of a move at speed 1
_BLUR_S = 0.08  # rounds polyline corners; shorter than half a dwell
_CLEARANCE_M = 0.0015  # suction face stops this far above a box top


@dataclass
class _Path:
    """The un-timed hand path being built: a pose per nominal tick and the gripper events."""

    poses: list[np.ndarray] = field(default_factory=list)
    events: list[tuple[int, bool]] = field(default_factory=list)
    noisy: list[tuple[int, int]] = field(default_factory=list)

    @property
    def last(self) -> np.ndarray:
        return self.poses[-1][-1]

    @property
    def ticks(self) -> int:
        return sum(len(p) for p in self.poses)

    def move(self, *targets: np.ndarray, duration: float | None = None) -> None:
        """Minimum-jerk move from the current pose along the polyline through ``targets``."""
        keys = np.vstack([self.last, *targets])
        seg = np.linalg.norm(np.diff(keys[:, :3], axis=0), axis=1)
        length = float(seg.sum())
        if duration is None:
            duration = max(0.6, 1.5 * length / _SPEED_MPS)
        n = max(2, int(round(duration * NOMINAL_HZ)))
        phase = np.linspace(0.0, 1.0, n + 1)[1:]
        phase = 10 * phase**3 - 15 * phase**4 + 6 * phase**5
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        # orientation-only moves (zero length) are spread evenly over the key poses
        knots = cum / length if length > 1e-9 else np.linspace(0.0, 1.0, len(keys))
        out = np.empty((n, 7))
        for d in range(7):
            out[:, d] = np.interp(phase, knots, keys[:, d])
        out[:, 3:] = normalize(out[:, 3:])
        self.poses.append(out)

    def hold(self, duration: float) -> None:
        self.poses.append(np.repeat(self.last[None], max(1, int(round(duration * NOMINAL_HZ))), axis=0))

    def grip(self, on: bool, dwell: float = 0.5) -> None:
        """Dwell at the current pose and switch the vacuum half-way through."""
        self.hold(dwell / 2.0)
        self.events.append((self.ticks, on))
        self.hold(dwell / 2.0)

    def array(self) -> np.ndarray:
        path = np.concatenate(self.poses)
        return _blur(path, _BLUR_S * NOMINAL_HZ)


def _blur(x: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur along axis 0 with edge padding; quaternions renormalised."""
    half = int(3 * sigma)
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(x, ((half, half), (0, 0)), mode="edge")
    out = np.stack([np.convolve(padded[:, d], kernel, mode="valid") for d in range(x.shape[1])], axis=1)
    out[:, 3:] = normalize(out[:, 3:])
    return out


def _turn(q: np.ndarray, yaw_deg: float, tilt_deg: float = 0.0, tilt_axis: float = 0.0) -> np.ndarray:
    """``q`` turned about world z by ``yaw_deg`` and tilted about a horizontal axis."""
    yaw = from_axis_angle([0, 0, 1], np.radians(yaw_deg))
    tilt = from_axis_angle([np.cos(tilt_axis), np.sin(tilt_axis), 0.0], np.radians(tilt_deg))
    return normalize(multiply(tilt, multiply(yaw, q)))


def arm_path(
    style: TeacherStyle,
    arm: str,
    home: np.ndarray,
    box: np.ndarray,
    box_size: np.ndarray,
    goal: np.ndarray,
    rng: np.random.Generator,
) -> tuple[np.ndarray, list[tuple[int, bool]], list[tuple[int, int]]]:
    """The un-timed hand path of one arm: pick the box at ``box``, place it at ``goal``, retreat.

    Parameters
    ----------
    home : ndarray, shape (7,)
        Start and retreat pose of the tool tip.
    box, goal : ndarray, shape (7,)
        The box's pose now and where its centre should end up.
    box_size : ndarray, shape (3,)

    Returns
    -------
    path : ndarray, shape (m, 7)
        Tool-tip poses on the nominal 250 Hz grid.
    events : list of (tick, on)
        Where the vacuum switches.
    noisy : list of (start_tick, stop_tick)
        The stretch (lift and carry) a ``jerky`` mistake shakes and yanks.
    """
    mistake = style.mistake if style.mistake_arm == arm else None
    top = np.array([0.0, 0.0, box_size[2] / 2.0 + _CLEARANCE_M])
    offset = np.array([*style.grasp_offset[arm], 0.0]) + top
    q_grasp = _turn(home[3:], 0.0)
    grasp = np.concatenate([box[:3] + offset, q_grasp])
    place = np.concatenate([goal[:3] + offset + [*style.place_error[arm], 0.0], q_grasp])
    up = np.array([0.0, 0.0, 1.0])
    lift = grasp.copy()
    lift[:3] += up * style.lift_height
    pre_place = place.copy()
    pre_place[:3] += up * style.approach_height
    via = (lift + pre_place) / 2.0
    via[:3] += np.asarray(style.via_offset) + up * 0.03
    via[3:] = _turn(q_grasp, style.carry_yaw_deg, style.carry_tilt_deg, rng.uniform(0, 2 * np.pi))
    pre_grasp = grasp.copy()
    pre_grasp[:3] += up * style.approach_height
    pauses = list(style.hesitations)

    def maybe_pause() -> None:  # a hesitation at one of the natural break points
        if pauses and rng.random() < 0.5:
            path.hold(pauses.pop())

    path = _Path(poses=[home[None].copy()])
    path.hold(style.idle_s)
    path.move(pre_grasp)
    maybe_pause()
    path.move(grasp, duration=0.5 + style.approach_height / 0.12)
    path.grip(True)
    if mistake == "regrasp":  # starts lifting, the box slips off and drops; back down, grasps again
        slip = rng.uniform(0.06, 0.12)  # a visible part of the lift, not a twitch
        bump = grasp.copy()
        bump[:3] += up * slip
        path.move(bump, duration=0.4 + slip / 0.15)
        path.grip(False, dwell=0.3)
        path.hold(rng.uniform(0.2, 0.5))  # the teacher reacts
        path.move(grasp, duration=0.5 + slip / 0.12)
        path.grip(True)
    start = path.ticks  # a jerky teacher yanks from the lift on
    path.move(lift, duration=0.5 + style.lift_height / 0.15)
    maybe_pause()
    carry = [via, pre_place]
    if mistake == "detour":  # swings far out to the side and back
        side = np.cross(up, pre_place[:3] - lift[:3])
        side /= np.linalg.norm(side) + 1e-12
        swing = via.copy()
        swing[:3] += side * rng.uniform(0.15, 0.25) * rng.choice([-1, 1]) + up * rng.uniform(0.05, 0.1)
        carry = [swing, via, pre_place]
    if mistake == "overshoot":  # carries past the goal and comes back
        ahead = pre_place[:3] - lift[:3]
        ahead[2] = 0.0
        ahead /= np.linalg.norm(ahead) + 1e-12
        beyond = pre_place.copy()
        beyond[:3] += ahead * rng.uniform(0.08, 0.15)
        beyond[2] = max(beyond[2], lift[2])  # overshoots at carrying height, above the other boxes
        carry = [via, beyond]
    path.move(*carry)
    if mistake == "overshoot":
        path.move(pre_place, duration=0.8)
    noisy = [(start, path.ticks)] if mistake == "jerky" else []
    maybe_pause()
    path.move(place, duration=0.5 + style.approach_height / 0.12)
    path.grip(False)
    above = place.copy()
    above[:3] += up * rng.uniform(0.08, 0.15)
    path.move(above, duration=0.7)
    retreat = home.copy()
    retreat[:3] += rng.uniform(-STYLE["retreat_m"], STYLE["retreat_m"], 3)
    path.move(retreat)
    path.hold(0.3)
    return path.array(), path.events, noisy
