"""The words of matching: what differed, what was compared (``online.match_why``), the scene."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfd.online.relations import relations, rigid_fit
from lfd.types import Candidate, CandidateScore, ObjectObservation, StoredObject

__all__ = ["describe", "differences", "scene_text", "match_why"]


def describe(obj: StoredObject) -> str:
    """``left_pick_1 (A, size 0.060x0.060x0.060 m)``."""
    size = "x".join(f"{v:.3f}" for v in obj.size)
    return f"{'/'.join(obj.labels)} ({obj.perceived}, size {size} m)"


def differences(
    cand: Candidate,
    scene: list[ObjectObservation],
    rows: np.ndarray,
    cols: np.ndarray,
    dsize: np.ndarray,
    dpos: np.ndarray,
    fits: np.ndarray,
    size_tol: float,
    pos_tol: float,
) -> list[str]:
    """What keeps each of the candidate's objects from fitting its assigned scene object (blocks (k, n))."""
    diffs = []
    partner = dict(zip(rows.tolist(), cols.tolist()))
    if len(cand.objects) > len(scene):
        diffs.append(f"the task needs {len(cand.objects)} objects, the scene has {len(scene)}")
    for i, obj in enumerate(cand.objects):
        j = partner.get(i)
        if j is None:
            near = int(np.argmin(dsize[i]))
            diffs.append(
                f"{describe(obj)} is missing from the scene (closest in size: {scene[near].name!r}, "
                f"{dsize[i, near]:.3f} m off)"
            )
        elif not fits[i, j]:
            what = []
            if dsize[i, j] > size_tol:
                what.append(f"size by {dsize[i, j]:.3f} m (size_tolerance_m={size_tol:g})")
            if dpos[i, j] > pos_tol:
                what.append(f"position by {dpos[i, j]:.3f} m (position_tolerance_m={pos_tol:g})")
            diffs.append(f"{describe(obj)} vs scene object {scene[j].name!r} differs in " + " and ".join(what))
    return diffs


def scene_text(scene: Sequence[ObjectObservation]) -> str:
    """Every scene object with its size and position."""
    return (
        ", ".join(
            f"{o.name} (size {'x'.join(f'{v:.3f}' for v in o.size)} m at {np.round(o.pose[:3], 3).tolist()})"
            for o in scene
        )
        or "none"
    )


def _graph_text(objs: Sequence[StoredObject]) -> str:
    graph = relations(np.array([o.position for o in objs]), np.array([o.size for o in objs]))
    words = [
        f"{objs[i].perceived} {'on' if r == 'on' else 'beside'} {objs[j].perceived}" for (i, j), r in graph.items()
    ]
    return ", ".join(words) or "every box apart from the others"


def match_why(
    best: CandidateScore,
    candidates: Sequence[Candidate],
    scene: Sequence[ObjectObservation],
    size_tol: float,
    pos_tol: float | None,
    workspace: Mapping[str, Mapping[str, Any]] | None,
    margin_m: float | None,
) -> str:
    """What matching compared to find ``best`` (``online.match_why``): sizes, relations, the rigid move, the reach."""
    cand = next(c for c in candidates if (c.name, c.version) == (best.name, best.version))
    by_name = {o.name: o for o in scene}
    seen = [by_name[best.assignment[o.labels[0]]] for o in cand.objects]
    demo_xy = np.array([o.position[:2] for o in cand.objects])
    scene_xy = np.array([o.pose[:2] for o in seen])
    shift, turn, residual = rigid_fit(demo_xy, scene_xy)
    moved = np.linalg.norm(scene_xy - demo_xy, axis=1)
    gate = "" if pos_tol is None else f", within position_tolerance_m={pos_tol:g}"
    parts = [
        f"task {best.name!r} v{best.version}: its {len(cand.objects)} objects found by size "
        f"(size_tolerance_m={size_tol:g}{gate}) and by how they stand ({_graph_text(cand.objects)}: as demonstrated)",
        f"up to a rigid move of the scene (moved {float(np.linalg.norm(shift)):.2f} m and turned {turn:.0f} deg, "
        f"the boxes at most {residual:.2f} m from that move)",
        f"pose distance {float(moved.mean()):.2f} m on average, {float(moved.max()):.2f} m at most "
        f"(score {best.score:.2f})",
    ]
    if margin_m is not None:
        parts.append(f"every box within {margin_m:.2f} m of its demonstrated place")
    if workspace:
        robots = sorted({str(info.get("robot", "robot")) for info in workspace.values()})
        parts.append(f"every box within the {'/'.join(robots)}'s reach")
    else:
        parts.append("the robot's workspace not checked (the executor declares none)")
    return "; ".join(parts)


def refusal(refused: Sequence[CandidateScore], n: int, scene: Sequence[ObjectObservation], margin_m: float) -> Any:
    """The :class:`NoMatchError` of a scene that ``n`` tasks match but cannot reach (``refused``: the first few)."""
    from lfd.errors import NoMatchError

    lines = "; ".join(f"{s.name!r} v{s.version}: " + "; ".join(s.refused) for s in refused)
    why = (
        f"refused: the scene's boxes match {n} task(s) by size and by how they stand to each other, "
        f"but are beyond what the task can reach ({lines})"
    )
    return NoMatchError(
        f"No task is done on this scene: {why}. Expected the boxes within the robot's workspace and within "
        f"{margin_m:.2f} m of where the demonstrations had them, received scene {scene_text(scene)}. Move the "
        "boxes closer to the robot and to their demonstrated places, or teach the task with the boxes there "
        "(python -m lfd stage=learn).",
        why,
    )
