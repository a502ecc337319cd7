"""A simulated teacher's habits (:class:`TeacherStyle`), drawn from seeded spreads (:data:`STYLE`).

Timing varies widely (speed, a smooth re-timing, pauses: DTW absorbs it); the spatial habits
are those of people shown the same task, a few centimetres and degrees apart. A teacher may
make one of :data:`MISTAKES` on one arm. Used by :mod:`lfd_pybullet.teacher`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TypedDict

import numpy as np

__all__ = ["MISTAKES", "STYLE", "TeacherStyle", "sample_style"]

MISTAKES = ("detour", "regrasp", "overshoot", "jerky")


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
