"""The arm models' joint limits that an exported program must keep, and where each number comes from.

- Positions: the URDF the cell loads (``ur10``/``ur5``: example-robot-data's
  ``*_joint_limited_robot.urdf``, +-pi on every joint; ``kuka_iiwa``: pybullet_data's
  ``kuka_iiwa/model.urdf``, +-170/120/170/120/170/120/175 deg).
- Velocities: the smaller of the URDF's and the datasheet's. UR10 (CB3) datasheet: base and
  shoulder 120 deg/s, elbow and wrists 180 deg/s (the URDF says 2.16, 2.16, 3.15, 3.2, 3.2, 3.2
  rad/s); UR5: 180 deg/s on every joint; KUKA LBR iiwa 14 R820 datasheet: 85, 85, 100, 75, 130,
  135, 135 deg/s (the URDF says 10 rad/s).
- Accelerations: neither URDFs nor datasheets give any (the arms are limited by their torques).
  5 rad/s^2 per joint is Universal Robots' own choice for planning, in ur_moveit_config's
  ``joint_limits.yaml``; lfd takes it for the iiwa too.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["DATASHEETS", "joint_limits", "position_margins"]

_UR_SOURCE = (
    "URDF positions; Universal Robots {model} datasheet speeds; 5 rad/s^2 from ur_moveit_config's joint_limits.yaml"
)

#: per model: its name, datasheet velocities (deg/s), accelerations (rad/s^2) and the source of the numbers
DATASHEETS: dict[str, dict[str, Any]] = {
    "ur10": {
        "robot": "UR10",
        "velocity_deg": (120, 120, 180, 180, 180, 180),
        "acceleration": (5.0,) * 6,
        "source": _UR_SOURCE.format(model="UR10"),
    },
    "ur5": {
        "robot": "UR5",
        "velocity_deg": (180,) * 6,
        "acceleration": (5.0,) * 6,
        "source": _UR_SOURCE.format(model="UR5"),
    },
    "kuka_iiwa": {
        "robot": "KUKA LBR iiwa 14 R820",
        "velocity_deg": (85, 85, 100, 75, 130, 135, 135),
        "acceleration": (5.0,) * 7,
        "source": "URDF positions; KUKA LBR iiwa 14 R820 datasheet speeds; 5 rad/s^2 as for the UR",
    },
}


def joint_limits(model: str, lower: np.ndarray, upper: np.ndarray, urdf_velocity: np.ndarray) -> dict[str, Any]:
    """The limits of the arm model ``model`` (its URDF's ``lower``, ``upper``, ``urdf_velocity``, (n,) each).

    Returns ``robot``, ``lower``, ``upper``, ``velocity``, ``acceleration`` ((n,) arrays) and ``source``.
    """
    sheet = DATASHEETS[model]
    velocity = np.radians(np.asarray(sheet["velocity_deg"], float))
    urdf_velocity = np.asarray(urdf_velocity, float)
    velocity = np.where(urdf_velocity > 0, np.minimum(velocity, urdf_velocity), velocity)
    return {
        "robot": sheet["robot"],
        "lower": np.asarray(lower, float),
        "upper": np.asarray(upper, float),
        "velocity": velocity,
        "acceleration": np.asarray(sheet["acceleration"], float),
        "source": sheet["source"],
    }


def position_margins(
    world: Any, commands: dict[str, list[tuple[float, np.ndarray, bool]]]
) -> tuple[bool, dict[str, Any]]:
    """Whether every commanded joint target is inside its position range (its ends included); per arm the closest
    one to a limit."""
    ok, out = True, {}
    lower, upper = world._limits[:, 0], world._limits[:, 1]
    for arm, ticks in commands.items():
        if not ticks:
            continue
        q = np.array([c[1] for c in ticks])
        margin = np.minimum(q - lower, upper - q)
        k, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
        # on the limit is inside: pybullet's IK clamps its answer to the range, as a controller accepts it
        inside = bool(margin[k, j] >= -1e-9)
        ok = ok and inside
        out[arm] = {
            "margin_rad": float(margin[k, j]),
            "joint": world.joint_names(arm)[j],
            "t": round(float(ticks[k][0]), 3),
            "inside": inside,
        }
    return ok, out
