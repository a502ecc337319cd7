"""Box bodies of the simulated cell: the static furniture and the boxes the arms move."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeAlias

import numpy as np

from lfd.quaternion import from_axis_angle, rotate
from lfd.types import ObjectObservation
from lfd_pybullet.layout import WorldLayout
from lfd_pybullet.quiet import pybullet

COLORS = {"A": (0.85, 0.25, 0.2, 1), "B": (0.2, 0.45, 0.85, 1), "C": (0.95, 0.75, 0.2, 1)}
_OTHER_COLOR = (0.5, 0.7, 0.4, 1)
_DENSITY = 500.0  # kg/m3 for a box the layout does not know: light wood

Vector: TypeAlias = Sequence[float] | np.ndarray  # a position, size or quaternion: list, tuple or array


def box_body(p: Any, size: Vector, mass: float, rgba: Sequence[float], center: Vector, q: Vector = (0, 0, 0, 1)) -> int:
    """A box body (static when ``mass`` is 0) of edge lengths ``size`` (3,); returns its id."""
    half = [float(s) / 2.0 for s in size]
    col = p.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
    vis = p.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba))
    return p.createMultiBody(mass, col, vis, list(center), list(q))


def _mass(layout: WorldLayout, name: str, size: np.ndarray) -> float:
    for spec in layout.objects:
        if spec.name == name:
            return spec.mass
    return float(np.prod(size) * _DENSITY)


def place_boxes(
    p: Any,
    bodies: dict[str, int],
    sizes: dict[str, np.ndarray],
    objects: Sequence[ObjectObservation],
    layout: WorldLayout,
    rest_on_table: bool,
) -> None:
    """Make the movable boxes exactly ``objects``: create, resize, remove and place them.

    ``bodies`` and ``sizes`` (by name) are updated in place. With ``rest_on_table`` each
    box keeps its x, y and yaw but stands flat on the table top (a perceived pose with
    camera noise would otherwise float or sink).
    """
    wanted = {o.name for o in objects}
    for name in [n for n in bodies if n not in wanted]:
        p.removeBody(bodies.pop(name))
        sizes.pop(name)
    for obj in objects:
        size = np.asarray(obj.size, float)
        pos, q = np.array(obj.pose[:3], float), np.array(obj.pose[3:], float)
        if rest_on_table:
            x_axis = rotate(q, [1.0, 0.0, 0.0])
            q = from_axis_angle([0, 0, 1], np.arctan2(x_axis[1], x_axis[0]))
            pos[2] = layout.table_height + size[2] / 2.0
        if obj.name in bodies and not np.allclose(sizes[obj.name], size, atol=1e-6):
            p.removeBody(bodies.pop(obj.name))
        if obj.name not in bodies:
            body = box_body(p, size, _mass(layout, obj.name, size), COLORS.get(obj.name, _OTHER_COLOR), pos, q)
            p.changeDynamics(body, -1, lateralFriction=0.8, spinningFriction=0.001, restitution=0.0)
            bodies[obj.name], sizes[obj.name] = body, size
        p.resetBasePositionAndOrientation(bodies[obj.name], pos.tolist(), q.tolist())
        p.resetBaseVelocity(bodies[obj.name], [0, 0, 0], [0, 0, 0])
