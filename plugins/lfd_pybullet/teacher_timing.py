"""A teacher's hand path played in time (:func:`retime`): fluctuating speed, tremor, and a jerky teacher's yanks.

Pure numpy; the path comes from :func:`lfd_pybullet.teacher.arm_path` on the nominal grid :data:`NOMINAL_HZ`.
"""

from __future__ import annotations

import numpy as np

from lfd.geometry import min_jerk
from lfd.quaternion import from_axis_angle, multiply, normalize
from lfd_pybullet.teacher_style import TeacherStyle

__all__ = ["NOMINAL_HZ", "retime"]

NOMINAL_HZ = 250.0  # grid of the un-timed path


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
    n_max = int(4.0 * m / NOMINAL_HZ * rate_hz / style.speed) + 2
    t = np.arange(n_max) * dt
    wobble = sum(np.sin(2 * np.pi * f * t + ph) for f, ph in zip(style.retime_hz, style.retime_phase)) / 3.0
    speed = np.clip(style.speed * (1.0 + style.retime_amplitude * wobble), 0.3 * style.speed, None)
    s = np.concatenate([[0.0], np.cumsum(speed[:-1]) * dt * NOMINAL_HZ])  # nominal tick reached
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
