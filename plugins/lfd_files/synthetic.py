"""``source=synthetic``: deterministic pick-and-place demonstrations for tests and benchmarks.

Every recording follows one smooth base motion per arm: from a start pose down to
a pick object, a grasp, a lifted carry to a place object, a release and a retreat.
Each recording re-times it with its own smooth monotone warp (so the lengths and
speeds differ, which is what DTW is for) and adds Gaussian noise. ``n_outliers``
recordings take a big detour on the way (``meta["outlier"] = True``): a good
selector should not pick them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from lfd.checks import check_recordings
from lfd.errors import ParameterError
from lfd.geometry import min_jerk
from lfd.params import Interval
from lfd.quaternion import from_axis_angle, make_continuous, multiply, normalize
from lfd.stages import Source
from lfd.types import ARMS, ArmStream, ObjectObservation, Recording

GRASP_PHASE = 0.35
RELEASE_PHASE = 0.70
BOX = np.array([0.05, 0.05, 0.05])
# Waypoints of the left arm (x, y, z) in metres at phases 0, GRASP, RELEASE, 1; the right arm mirrors y.
_WAYPOINTS = np.array([[0.35, 0.30, 0.30], [0.50, 0.25, 0.05], [0.60, 0.05, 0.10], [0.40, 0.10, 0.30]])
_PHASES = np.array([0.0, GRASP_PHASE, RELEASE_PHASE, 1.0])
_OBJECTS = {"left": ("A", "C"), "right": ("B", "D")}  # (pick, place) per arm
_DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # gripper pointing down: half a turn about x (scalar last)


def base_pose(phase: np.ndarray, arm: str, detour: float = 0.0) -> np.ndarray:
    """The base motion at ``phase`` in [0, 1].

    Parameters
    ----------
    phase : ndarray, shape (n,)
    arm : {"left", "right"}
    detour : float
        Metres of an extra excursion (up and outwards) between start and grasp.

    Returns
    -------
    ndarray, shape (n, 7)
        ``(x, y, z, qx, qy, qz, qw)``, unit quaternions.
    """
    phase = np.clip(phase, 0.0, 1.0)
    seg = np.clip(np.searchsorted(_PHASES, phase, side="right") - 1, 0, len(_PHASES) - 2)
    u = (phase - _PHASES[seg]) / (_PHASES[seg + 1] - _PHASES[seg])
    s = min_jerk(u)[:, None]
    pos = _WAYPOINTS[seg] * (1.0 - s) + _WAYPOINTS[seg + 1] * s
    carry = seg == 1
    pos[carry, 2] += 0.15 * np.sin(np.pi * u[carry]) ** 2  # lift the object over the table
    approach = seg == 0
    pos[approach, 1:] += detour * np.sin(np.pi * u[approach, None]) ** 2 * np.array([0.6, 0.8])
    if arm == "right":
        pos[:, 1] *= -1.0
    yaw = 0.6 * np.sin(np.pi * phase) * (1.0 if arm == "left" else -1.0)
    quat = multiply(from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw), _DOWN)
    return np.hstack([pos, quat])


def _warp(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random smooth monotone map of [0, 1] onto itself, sampled at n points."""
    u = np.linspace(0.0, 1.0, n)
    k = np.arange(1, 4)
    a = rng.uniform(-1.0, 1.0, size=3)
    a *= 0.6 / np.abs(a).sum()  # sum |a_k| < 1 keeps the derivative 1 + sum a_k cos(k pi u) positive
    return u + (a[:, None] * np.sin(np.pi * k[:, None] * u) / (np.pi * k[:, None])).sum(axis=0)


class SyntheticSource(Source):
    """Deterministic synthetic demonstrations: identical ``seed``, identical recordings.

    Parameters
    ----------
    n_recordings : int, default 6
    n_samples : int, default 300
        Mean length; each recording has between 0.75 and 1.25 times as many samples.
    arms : list of str, default ("left",)
        ``"left"`` and/or ``"right"``; every recording has all of them.
    noise : float, default 0.002
        Standard deviation of the Gaussian noise, metres on positions (and the same
        number on the quaternion components before re-normalising).
    n_outliers : int, default 1
        How many recordings take a 0.25 m detour; ``meta["outlier"]`` marks them.
    seed : int, default 0
        Decides everything (lengths, warps, noise, which recordings are outliers).
    rate_hz : float, default 100.0
    """

    live: ClassVar[bool] = False
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {
        "n_recordings": [Interval(int, 1, None)],
        "n_samples": [Interval(int, 8, None)],
        "arms": [list],
        "noise": [Interval(float, 0, None)],
        "n_outliers": [Interval(int, 0, None)],
        "seed": [Interval(int, 0, None)],
        "rate_hz": [Interval(float, 0, None, closed="neither")],
    }

    def __init__(
        self,
        n_recordings: int = 6,
        n_samples: int = 300,
        arms: list[str] | tuple[str, ...] = ("left",),
        noise: float = 0.002,
        n_outliers: int = 1,
        seed: int = 0,
        rate_hz: float = 100.0,
    ) -> None:
        self.n_recordings = n_recordings
        self.n_samples = n_samples
        self.arms = arms
        self.noise = noise
        self.n_outliers = n_outliers
        self.seed = seed
        self.rate_hz = rate_hz

    def _check(self) -> None:
        self.validate_params()
        bad = [a for a in self.arms if a not in ARMS]
        if bad or not self.arms or len(set(self.arms)) != len(self.arms):
            raise ParameterError(
                f"The 'arms' parameter of SyntheticSource must be a non-empty list of distinct arms from "
                f"{list(ARMS)}. Got {list(self.arms)!r} instead."
            )
        if self.n_outliers >= self.n_recordings:
            raise ParameterError(
                f"The 'n_outliers' parameter of SyntheticSource must be smaller than n_recordings="
                f"{self.n_recordings} (at least one regular demonstration). Got {self.n_outliers} instead."
            )

    def load(
        self, *, seed: int = 0, start: int = 0, progress: Callable[[int, int], None] | None = None
    ) -> list[Recording]:
        """The recordings; ``seed``, ``start`` and ``progress`` are ignored (the constructor's ``seed`` decides).

        Returns
        -------
        list of Recording
            ``name`` ``"synthetic-<i>"``, ``meta`` with ``source``, ``index``, ``outlier``,
            ``grasp_phase``, ``release_phase``; objects: pick and place boxes per arm.
        """
        self._check()
        rng = np.random.default_rng(self.seed)
        outliers = set(rng.choice(self.n_recordings, size=self.n_outliers, replace=False).tolist())
        lo, hi = int(0.75 * self.n_samples), int(1.25 * self.n_samples)
        recordings = []
        for i in range(self.n_recordings):
            n = int(rng.integers(lo, hi + 1))
            t = np.arange(n) / float(self.rate_hz)
            streams = {arm: self._stream(rng, t, arm, 0.25 if i in outliers else 0.0) for arm in self.arms}
            meta = {
                "source": "synthetic",
                "index": i,
                "outlier": i in outliers,
                "grasp_phase": GRASP_PHASE,
                "release_phase": RELEASE_PHASE,
            }
            recordings.append(
                Recording(
                    arms=streams, objects=self._objects(), teacher=f"synthetic-{i}", name=f"synthetic-{i}", meta=meta
                )
            )
        check_recordings(recordings)
        return recordings

    def _stream(self, rng: np.random.Generator, t: np.ndarray, arm: str, detour: float) -> ArmStream:
        phase = _warp(rng, len(t))
        pose = base_pose(phase, arm, detour)
        pose += rng.normal(0.0, float(self.noise), size=pose.shape)
        pose[:, 3:] = make_continuous(normalize(pose[:, 3:]))
        return ArmStream(t=t, pose=pose, gripper=(phase >= GRASP_PHASE) & (phase < RELEASE_PHASE))

    def _objects(self) -> tuple[ObjectObservation, ...]:
        """Pick and place boxes under the grasp and release points of each arm."""
        objects = []
        for arm in self.arms:
            pick, place = (base_pose(np.array([p]), arm)[0] for p in (GRASP_PHASE, RELEASE_PHASE))
            for name, centre in zip(
                _OBJECTS[arm],
                (
                    [pick[0], pick[1], BOX[2] / 2],  # on the table, grasped from above
                    [place[0], place[1], place[2] - BOX[2]],
                ),
            ):  # the carried box lands on top of it
                objects.append(ObjectObservation(name, np.r_[centre, 0.0, 0.0, 0.0, 1.0], BOX))
        return tuple(objects)
