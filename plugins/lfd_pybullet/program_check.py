"""Collisions of what an exported program adds to the previewed plan: the holds at the start and the approaches.

The preview plays each arm's plan and checks it; an exported program (``stage=export``) also has
each arm stand at its start configuration until its turn and move from there to the plan's first
point. :func:`program_collisions` sets the arms (kinematically, no physics) where the program has
them every ``step_s`` while any arm is not yet on its plan, with the boxes where they stood when
the arm then acting began its turn, and asks pybullet for the closest points of each such arm's
links to the table, the torso, the boxes, the obstacles and the other arm's links.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.types import ObjectObservation
from lfd_pybullet.obstacles import _link_name, place_obstacles

__all__ = ["program_collisions"]


def _at(program: dict[str, Any], tau: float) -> np.ndarray:
    t, q = np.asarray(program["t"], float), np.asarray(program["q"], float)
    return np.stack([np.interp(tau, t, q[:, j]) for j in range(q.shape[1])])


def program_collisions(
    world: Any,
    scene: Sequence[ObjectObservation],
    obstacles: Sequence[ObjectObservation],
    programs: dict[str, dict[str, Any]],
    boxes_at_turn: dict[str, dict[str, np.ndarray]],
    step_s: float = 0.04,
    limit: int = 5,
) -> list[dict[str, Any]]:
    """The contacts of the arms' holds and approaches (see the module docstring), at most ``limit``.

    Parameters
    ----------
    programs : dict of arm to dict
        ``t`` (k,) s, ``q`` (k, n) rad, ``turn`` and ``reached`` (s): when the arm leaves its start,
        when it is on the plan's first point.
    boxes_at_turn : dict of arm to dict
        Each box's pose (7,) when the arm began its turn in the preview.

    Returns
    -------
    list of dict
        ``{"t": s, "arm": arm, "link": URDF link name, "with": what it touches}``, earliest first.
    """
    p = world._client
    place_obstacles(world, obstacles)
    world.reset(objects=list(scene))
    others: dict[int, str] = {world._table: "the table"}
    others.update({body: f"box {name}" for name, body in world._boxes.items()})
    others.update({body: f"obstacle {name}" for name, body in world.obstacle_bodies.items()})
    arms = {body: arm for arm, body in world._arms.items()}
    for i in range(p.getNumBodies()):
        body = p.getBodyUniqueId(i)
        if body not in others and body not in arms:
            others[body] = "the cell's torso or floor"
    end = max(float(np.asarray(prog["t"])[-1]) for prog in programs.values())
    last = max(float(prog["reached"]) for prog in programs.values())
    found: list[dict[str, Any]] = []
    shown_boxes: str | None = None
    for tau in np.arange(0.0, min(last, end) + step_s / 2, step_s):
        acting = max((a for a in programs if programs[a]["turn"] <= tau), key=lambda a: programs[a]["turn"])
        if acting != shown_boxes and acting in boxes_at_turn:
            for name, pose in boxes_at_turn[acting].items():
                if name in world._boxes:
                    p.resetBasePositionAndOrientation(world._boxes[name], list(pose[:3]), list(pose[3:]))
            shown_boxes = acting
        for arm, prog in programs.items():
            for j, a in zip(world._joints[arm], _at(prog, float(tau))):
                p.resetJointState(world._arms[arm], j, a)
        for arm, prog in programs.items():
            if tau > float(prog["reached"]) + 1e-9:
                continue  # on its previewed plan: the preview checked it
            body = world._arms[arm]
            targets = {**others, **{b: f"the {a} arm" for b, a in arms.items() if a != arm}}
            for other, what in targets.items():
                for point in p.getClosestPoints(bodyA=body, bodyB=other, distance=0.0):
                    if point[3] < world._joints[arm][0] and what == "the cell's torso or floor":
                        continue  # the base (and what is fixed to it) bolted to the torso
                    found.append(
                        {"t": round(float(tau), 3), "arm": arm, "link": _link_name(p, body, point[3]), "with": what}
                    )
                    break
            if len(found) >= limit:
                world.reset(objects=list(scene))
                return found
    world.reset(objects=list(scene))
    return found
