"""How far each arm of the simulated cell reaches: the workspace that matching refuses scenes beyond.

The reach is the manufacturer's figure for the tool flange from the base (the arm stretched out);
the vacuum gripper (:data:`lfd_pybullet.robots.GRIPPER_LENGTH_M`) comes on top of it, pointing down
onto a box (:mod:`lfd.online.reach`). The bases are the arms' mounts on the torso
(:class:`lfd_pybullet.layout.WorldLayout`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd_pybullet.layout import WorldLayout
from lfd_pybullet.robots import GRIPPER_LENGTH_M

__all__ = ["REACH_M", "workspace"]

#: per arm model: (name as a person says it, reach of the flange from the base in m, where the figure comes from)
REACH_M: dict[str, tuple[str, float, str]] = {
    "ur10": ("UR10", 1.30, "Universal Robots UR10 datasheet: reach 1300 mm"),
    "ur5": ("UR5", 0.85, "Universal Robots UR5 datasheet: reach 850 mm"),
    "kuka_iiwa": ("KUKA LBR iiwa 14 R820", 0.82, "KUKA LBR iiwa 14 R820 datasheet: reach 820 mm"),
}


def workspace(robot: str, layout: WorldLayout) -> dict[str, dict[str, Any]]:
    """Per arm of ``layout``: ``base`` (3,), ``reach_m``, ``tool_m``, ``robot`` and ``source`` for ``robot``'s model."""
    name, reach, source = REACH_M[robot]
    return {
        arm: {
            "base": np.asarray(mount, float).tolist(),
            "reach_m": reach,
            "tool_m": GRIPPER_LENGTH_M,
            "robot": name,
            "source": source,
        }
        for arm, mount in layout.arm_mounts.items()
    }
