"""Simulated human teachers: where each one's hand pulls the robot's end-effector.

A teacher guides one arm through pick, carry, place and retreat (paper actions
1-3 or 4-6). The hand path is a chain of moves, each a minimum-jerk profile
along a polyline of key poses (so a via-point is passed, not stopped at),
rounded by a short Gaussian blur. Each teacher has a personal seeded style
(:class:`TeacherStyle`): a smooth random re-timing (so recordings differ in
length), approach and lift heights, a via-point offset, a carrying orientation,
hand tremor (band-limited noise) and hesitations (pauses). A teacher may make one
mistake on one arm: ``detour``, ``regrasp``, ``overshoot`` or ``jerky``.
Pure numpy: the simulated arm follows the hand in :mod:`lfd_pybullet.source`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TypedDict

import numpy as np

from lfd.geometry import min_jerk
from lfd.quaternion import from_axis_angle, multiply, normalize

MISTAKES = ("detour", "regrasp", "overshoot", "jerky")
_NOMINAL_HZ = 250.0  # grid of the un-timed path
_SPEED_MPS = 0.3  # mean hand speed of a move at speed 1
_BLUR_S = 0.08  # rounds polyline corners; shorter than half a dwell
_CLEARANCE_M = 0.0015  # suction face stops this far above a box top


@dataclass(frozen=True)
class TeacherStyle:
    """One teacher's habits (all seeded). Lengths in metres, angles in degrees, times in seconds."""

    speed: float
    retime_amplitude: float
    retime_hz: list[float]
    retime_phase: list[float]
    approach_height: float
    lift_height: float
    via_offset: list[float]
    carry_yaw_deg: float
    carry_tilt_deg: float
    tremor_mm: float
    hesitations: list[float]
    idle_s: float
    mistake: str | None = None
    mistake_arm: str | None = None
    grasp_offset: dict[str, list[float]] = field(default_factory=dict)
    place_error: dict[str, list[float]] = field(default_factory=dict)

    def to_meta(self) -> dict:
        """JSON-serialisable copy for ``Recording.meta["style"]``."""
        return asdict(self)


# How much teachers differ in where they move the arm (metres, degrees). Timing
# varies widely (speed, re-timing, pauses: DTW absorbs it); the spatial habits
# are those of people shown the same task, a few centimetres and degrees apart,
# so that a mistake stands out against them as it does in a real session.
class _StyleSpread(TypedDict):
    approach_height: tuple[float, float]  # uniform range
    lift_height: tuple[float, float]  # uniform range
    via_std: tuple[float, float, float]  # normal spread in x, y, z
    carry_yaw_deg: float  # uniform in +-
    carry_tilt_deg: float  # uniform in [0, .]
    retreat_m: float  # uniform in +-


STYLE: _StyleSpread = {
    "approach_height": (0.05, 0.10),
    "lift_height": (0.12, 0.18),
    "via_std": (0.025, 0.025, 0.015),
    "carry_yaw_deg": 8.0,
    "carry_tilt_deg": 4.0,
    "retreat_m": 0.01,
}


def sample_style(rng: np.random.Generator, mistake_probability: float) -> TeacherStyle:
    """Draw a teacher's style; with ``mistake_probability`` it will make one mistake."""
    u = rng.uniform
    n_pauses = int(min(rng.poisson(0.8), 3))
    style = dict(
        speed=u(0.75, 1.3),
        retime_amplitude=u(0.1, 0.35),
        retime_hz=u(0.08, 0.4, 3).tolist(),
        retime_phase=u(0, 2 * np.pi, 3).tolist(),
        approach_height=u(*STYLE["approach_height"]),
        lift_height=u(*STYLE["lift_height"]),
        via_offset=(rng.normal(0, 1, 3) * STYLE["via_std"]).tolist(),
        carry_yaw_deg=u(-STYLE["carry_yaw_deg"], STYLE["carry_yaw_deg"]),
        carry_tilt_deg=u(0, STYLE["carry_tilt_deg"]),
        tremor_mm=u(0.2, 0.8),
        hesitations=u(0.3, 1.0, n_pauses).tolist(),
        idle_s=u(0.3, 0.8),
        grasp_offset={a: u(-0.008, 0.008, 2).tolist() for a in ("left", "right")},
        place_error={a: rng.normal(0, 0.003, 2).tolist() for a in ("left", "right")},
    )
    erred = rng.random() < mistake_probability
    kind, arm = MISTAKES[int(rng.integers(len(MISTAKES)))], ("left", "right")[int(rng.integers(2))]
    return TeacherStyle(**style, mistake=kind if erred else None, mistake_arm=arm if erred else None)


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
        n = max(2, int(round(duration * _NOMINAL_HZ)))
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
        self.poses.append(np.repeat(self.last[None], max(1, int(round(duration * _NOMINAL_HZ))), axis=0))

    def grip(self, on: bool, dwell: float = 0.5) -> None:
        """Dwell at the current pose and switch the vacuum half-way through."""
        self.hold(dwell / 2.0)
        self.events.append((self.ticks, on))
        self.hold(dwell / 2.0)

    def array(self) -> np.ndarray:
        path = np.concatenate(self.poses)
        return _blur(path, _BLUR_S * _NOMINAL_HZ)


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


def retime(
    path: np.ndarray,
    events: list[tuple[int, bool]],
    noisy: list[tuple[int, int]],
    style: TeacherStyle,
    rate_hz: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Play the un-timed path at the teacher's fluctuating speed, with tremor, at ``rate_hz``.

    Returns
    -------
    pose : ndarray, shape (n, 7)
        Hand (tool-tip target) pose per controller tick.
    grip : ndarray of bool, shape (n,)
        Vacuum command per tick.
    """
    m = len(path)
    dt = 1.0 / rate_hz
    n_max = int(4.0 * m / _NOMINAL_HZ * rate_hz / style.speed) + 2
    t = np.arange(n_max) * dt
    wobble = sum(np.sin(2 * np.pi * f * t + ph) for f, ph in zip(style.retime_hz, style.retime_phase)) / 3.0
    speed = np.clip(style.speed * (1.0 + style.retime_amplitude * wobble), 0.3 * style.speed, None)
    s = np.concatenate([[0.0], np.cumsum(speed[:-1]) * dt * _NOMINAL_HZ])  # nominal tick reached
    n = int(np.searchsorted(s, m - 1)) + 1
    s = np.minimum(s[:n], m - 1)
    ticks = np.arange(m)
    pose = np.stack([np.interp(s, ticks, path[:, d]) for d in range(7)], axis=1)
    pose[:, :3] += _band_noise(rng, n, rate_hz, 6.0, 12.0, style.tremor_mm * 1e-3)
    for lo, hi in noisy:  # a jerky stretch: strong shaking and a few yanks off the path
        mask = (s >= lo) & (s < hi)
        pose[mask, :3] += _band_noise(rng, n, rate_hz, 1.5, 4.0, rng.uniform(0.006, 0.01))[mask]
        pose[mask] = _yanks(pose[mask], rng, rate_hz)
    pose[:, 3:] = normalize(pose[:, 3:])
    grip = np.zeros(n, bool)
    for tick, on in events:
        grip[int(np.searchsorted(s, tick)) :] = on
    return pose, grip


def _yanks(pose: np.ndarray, rng: np.random.Generator, rate_hz: float) -> np.ndarray:
    """``pose`` (k, 7) with 3-5 yanks: the hand jerks the tool 3-6 cm off its path, twisting the
    wrist by 4-8 degrees, in a fraction of a second, then corrects back more slowly."""
    out = pose.copy()
    k = len(pose)
    n_yanks = min(int(rng.integers(3, 6)), int(k / (0.7 * rate_hz)))  # each fits in its share
    for i in range(n_yanks):
        rise, back = rng.uniform(0.1, 0.2) * rate_hz, rng.uniform(0.25, 0.45) * rate_hz
        width = int(rise + back)
        slot = k / n_yanks  # one yank per equal share of the stretch
        begin = int(i * slot + rng.uniform(0, slot - width))
        u = np.arange(width) / rise
        profile = np.where(u < 1, min_jerk(u), 1 - min_jerk((np.arange(width) - rise) / back))
        direction = np.array([*_unit_circle(rng), rng.uniform(0.0, 0.6)])  # never down, into the table
        direction /= np.linalg.norm(direction)
        out[begin : begin + width, :3] += np.outer(profile, direction) * rng.uniform(0.03, 0.06)
        twist = from_axis_angle([*_unit_circle(rng), 0.0], np.radians(rng.uniform(4, 8)) * profile)
        out[begin : begin + width, 3:] = multiply(twist, out[begin : begin + width, 3:])
    return out


def _unit_circle(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0, 2 * np.pi)
    return np.array([np.cos(angle), np.sin(angle)])


def _band_noise(rng: np.random.Generator, n: int, rate_hz: float, lo: float, hi: float, rms: float) -> np.ndarray:
    """Gaussian noise (n, 3) limited to [lo, hi] Hz, with the given RMS per axis."""
    spectrum = np.fft.rfft(rng.normal(size=(n, 3)), axis=0)
    freq = np.fft.rfftfreq(n, 1.0 / rate_hz)
    spectrum[(freq < lo) | (freq > hi)] = 0.0
    noise = np.fft.irfft(spectrum, n=n, axis=0)
    scale = noise.std(axis=0)
    return noise * np.divide(rms, scale, out=np.zeros(3), where=scale > 0)
