"""Obstacles in the simulated cell: static boxes, the arms' distance to them, and contacts with them.

The executor places the ``scene.obstacles`` as static boxes (:func:`place_obstacles`),
bends the reproduction around them with :func:`lfd.online.detour.detour`, checking
the arm's links kinematically (:func:`link_shortfall`: inverse kinematics of each
sample, then pybullet's closest points between every link and every obstacle), and
watches for contacts while it plays (:class:`ContactWatch`): any link of an arm, its
suction cup, or the box it holds touching an obstacle is a collision.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.online.avoidance import Extra
from lfd.types import ObjectObservation

__all__ = ["OBSTACLE_COLOR", "place_obstacles", "link_shortfall", "ContactWatch"]

OBSTACLE_COLOR = (0.45, 0.45, 0.5, 1.0)
_STRIDE = 3  # samples between two kinematic checks (the others are interpolated)


def place_obstacles(world: Any, obstacles: Sequence[ObjectObservation]) -> dict[str, int]:
    """Make the world's static obstacle boxes exactly ``obstacles``; return name -> body id."""
    from lfd_pybullet.bodies import box_body  # pybullet loads here, not at registration

    p = world._client
    for body in getattr(world, "obstacle_bodies", {}).values():
        p.removeBody(body)
    world.obstacle_bodies = {
        o.name: box_body(p, o.size, 0.0, OBSTACLE_COLOR, o.pose[:3], o.pose[3:]) for o in obstacles
    }
    return world.obstacle_bodies


def _closest(world: Any, body: int, reach: float) -> tuple[float, np.ndarray, int]:
    """The smallest distance from ``body`` to any obstacle within ``reach``, the push direction, the link."""
    best, direction, link = np.inf, np.zeros(3), -2
    for obstacle in world.obstacle_bodies.values():
        for point in world._client.getClosestPoints(bodyA=body, bodyB=obstacle, distance=reach):
            if point[8] < best:  # contactDistance; contactNormalOnB (index 7) points from the obstacle to body
                best, direction, link = float(point[8]), np.asarray(point[7], float), int(point[3])
    return best, direction, link


def link_shortfall(world: Any, arm: str, orientations: np.ndarray, clearance_m: float) -> Extra:
    """``extra`` for :func:`lfd.online.avoidance.avoid`: how far ``arm``'s links fall short of the clearance.

    Each checked sample's tool pose goes through inverse kinematics; the arm is set there
    (no physics step) and the links' closest points to the obstacles are read. The arm is
    left where the last sample put it: reset the world before playing.
    """
    body, joints = world._arms[arm], world._joints[arm]

    def extra(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = len(positions)
        checked = np.unique(np.r_[np.arange(0, m, _STRIDE), m - 1])
        short = np.full(m, -np.inf)
        direction = np.zeros((m, 3))
        for i in checked:
            q = world._ik(arm, np.concatenate([positions[i], orientations[i]]))
            for j, a in zip(joints, q):
                world._client.resetJointState(body, j, a)
            d, n, _ = _closest(world, body, clearance_m + 0.02)
            short[i], direction[i] = clearance_m - d, n
        for i in range(m):  # the samples in between take their nearer checked neighbour's
            k = checked[np.argmin(np.abs(checked - i))]
            short[i], direction[i] = short[k], direction[k]
        return short, direction

    return extra


def _link_name(client: Any, body: int, link: int) -> str:
    """The URDF name of ``body``'s link ``link`` (-1: its base link)."""
    return str((client.getBodyInfo(body)[0] if link < 0 else client.getJointInfo(body, link)[12]).decode())


class ContactWatch:
    """Collisions with the obstacles while a run plays, and the closest the arms came to them.

    ``collisions``: per arm, up to 20 contacts, each ``{"t": s, "obstacle": name, "with": "arm" or
    the held box's name, "link": pybullet link index, "link_name": its URDF name ("" for a box)}``.
    """

    def __init__(self, world: Any, every: int = 10) -> None:
        self.world, self.every, self.count = world, every, 0
        self.collisions: dict[str, list[dict[str, Any]]] = {}
        self.closest: dict[str, float] = {}

    def tick(self) -> None:
        w = self.world
        if not w.obstacle_bodies:
            return
        for arm, body in w._arms.items():
            bodies = [(body, "arm")]
            held = w.held(arm)
            if held is not None:
                bodies.append((w._boxes[held], held))
            for b, what in bodies:
                for name, obstacle in w.obstacle_bodies.items():
                    hits = w._client.getContactPoints(bodyA=b, bodyB=obstacle)
                    if hits and len(self.collisions.get(arm, [])) < 20:
                        link = int(hits[0][3])
                        self.collisions.setdefault(arm, []).append(
                            {
                                "t": round(float(w.time), 3),
                                "obstacle": name,
                                "with": what,
                                "link": link,
                                "link_name": _link_name(w._client, b, link) if what == "arm" else "",
                            }
                        )
                if self.count % self.every == 0:
                    d, _, _ = _closest(w, b, 0.5)
                    self.closest[arm] = min(self.closest.get(arm, np.inf), d)
        self.count += 1
