"""Which stored task does the perceived scene show? (paper section 4)

A task remembers its objects as perceived during the demonstrations. Several
labels may name one perceived object (C is ``left_place_1`` and
``right_place_1``); matching works on the *distinct* objects
(:func:`lfd.geometry.distinct_objects`).

For one candidate task, every distinct object is paired with one scene object
by an optimal assignment (``scipy.optimize.linear_sum_assignment``) on the cost

    cost(o, s) = 0.5 * size_diff(o, s) / size_tolerance_m
               + 0.5 * position_diff(o, s) / position_tolerance_m

where ``size_diff`` is the largest difference of the box dimensions (the two
horizontal sides are compared sorted, since a box turned a quarter turn is the
same box; boxes are upright) and ``position_diff`` the distance between the
box centres in metres. Orientation does not count: the executors follow
rotated objects. A pair *fits* when ``size_diff <= size_tolerance_m`` and
``position_diff <= position_tolerance_m``; a candidate matches when every one
of its objects has a fitting partner.

Score (in [0, 1]): ``(1 - mean cost of the pairs) * k / n``, with ``k`` the
task's distinct objects and ``n`` the scene's objects. 1 is a scene exactly as
demonstrated; a pair at both tolerances costs 1; extra scene objects that the
task does not explain lower the score (so the task that explains the whole
scene wins over one that explains part of it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from lfd.errors import NoMatchError
from lfd.geometry import distinct_objects
from lfd.types import Candidate, CandidateScore, MatchResult, ObjectObservation, StoredObject, Task

if TYPE_CHECKING:
    from lfd.io.library import TaskLibrary

__all__ = [
    "SIZE_TOLERANCE_M",
    "POSITION_TOLERANCE_M",
    "size_difference",
    "score_candidates",
    "best_match",
    "match",
    "assign",
]

SIZE_TOLERANCE_M = 0.01
POSITION_TOLERANCE_M = 0.10
_INFEASIBLE = 1e3  # added to a pair's cost so that the assignment prefers fitting pairs


def size_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest box-dimension difference between sizes (..., 3) and (..., 3), sides sorted."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    sa = np.concatenate([np.sort(a[..., :2], axis=-1), a[..., 2:]], axis=-1)
    sb = np.concatenate([np.sort(b[..., :2], axis=-1), b[..., 2:]], axis=-1)
    return np.abs(sa - sb).max(axis=-1)


def _describe(obj: StoredObject) -> str:
    size = "x".join(f"{v:.3f}" for v in obj.size)
    return f"{'/'.join(obj.labels)} ({obj.perceived}, size {size} m)"


def score_candidates(
    candidates: Sequence[Candidate],
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float = POSITION_TOLERANCE_M,
    position_scale_m: float | None = None,
    explain: bool = True,
) -> list[CandidateScore]:
    """Score every candidate against the scene (see module docstring); best first.

    ``position_scale_m`` replaces ``position_tolerance_m`` in the cost (not in
    the fit test); :func:`assign` uses it to keep position as a tie-breaker
    when the position tolerance is infinite. ``explain=False`` skips the
    text of the differences (the library explains only the nearest candidates).
    """
    from scipy.optimize import linear_sum_assignment

    scene = list(scene)
    n = len(scene)
    candidates = [c for c in candidates if c.objects]
    if n == 0 or not candidates:
        return []
    s_pos = np.array([o.pose[:3] for o in scene])
    s_size = np.array([o.size for o in scene])
    # One vectorised cost block for all stored objects of all candidates, then one assignment per candidate.
    stored = [obj for c in candidates for obj in c.objects]
    o_pos = np.array([o.position for o in stored]).reshape(-1, 3)
    o_size = np.array([o.size for o in stored]).reshape(-1, 3)
    dsize = size_difference(o_size[:, None, :], s_size[None, :, :])
    dpos = np.linalg.norm(o_pos[:, None, :] - s_pos[None, :, :], axis=-1)
    fits = (dsize <= size_tolerance_m) & (dpos <= position_tolerance_m)
    scale = position_tolerance_m if position_scale_m is None else position_scale_m
    cost = 0.5 * dsize / size_tolerance_m + 0.5 * dpos / scale
    penalised = cost + _INFEASIBLE * ~fits
    counts = np.array([len(c.objects) for c in candidates])
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pairs = [linear_sum_assignment(penalised[f : f + k]) for f, k in zip(first, counts)]
    owner = np.concatenate([np.full(len(r), i) for i, (r, _) in enumerate(pairs)])
    rows = np.concatenate([f + r for f, (r, _) in zip(first, pairs)])
    cols = np.concatenate([c for _, c in pairs])
    # Per candidate: do all its objects fit, and the mean cost (a missing object costs 1).
    misfits = np.bincount(owner, weights=~fits[rows, cols], minlength=len(candidates))
    assigned = np.bincount(owner, minlength=len(candidates))
    mean_cost = (np.bincount(owner, weights=cost[rows, cols], minlength=len(candidates)) + counts - assigned) / counts
    matched = (misfits == 0) & (assigned == counts)
    scores = np.where(matched, np.clip(1.0 - mean_cost, 0.0, None) * counts / np.maximum(n, counts), 0.0)
    out = []
    for i, cand in enumerate(candidates):
        r, c = pairs[i]
        assignment = {label: scene[j].name for a, j in zip(r, c) for label in cand.objects[a].labels}
        diffs = []
        if explain and not matched[i]:
            block = slice(first[i], first[i] + counts[i])
            diffs = _differences(
                cand, scene, r, c, dsize[block], dpos[block], fits[block], size_tolerance_m, position_tolerance_m
            )
        out.append(
            CandidateScore(
                cand.name,
                cand.version,
                bool(matched[i]),
                float(scores[i]),
                float(mean_cost[i]),
                assignment,
                tuple(diffs),
            )
        )
    out.sort(key=lambda s: (not s.matched, -s.score, s.cost, s.name, -s.version))
    return out


def _differences(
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
    """What keeps each of the candidate's objects from fitting its assigned scene object."""
    diffs = []
    partner = dict(zip(rows.tolist(), cols.tolist()))
    if len(cand.objects) > len(scene):
        diffs.append(f"the task needs {len(cand.objects)} objects, the scene has {len(scene)}")
    for i, obj in enumerate(cand.objects):
        j = partner.get(i)
        if j is None:
            near = int(np.argmin(dsize[i]))
            diffs.append(
                f"{_describe(obj)} is missing from the scene (closest in size: {scene[near].name!r}, "
                f"{dsize[i, near]:.3f} m off)"
            )
        elif not fits[i, j]:
            what = []
            if dsize[i, j] > size_tol:
                what.append(f"size by {dsize[i, j]:.3f} m (size_tolerance_m={size_tol:g})")
            if dpos[i, j] > pos_tol:
                what.append(f"position by {dpos[i, j]:.3f} m (position_tolerance_m={pos_tol:g})")
            diffs.append(f"{_describe(obj)} vs scene object {scene[j].name!r} differs in " + " and ".join(what))
    return diffs


def _scene_text(scene: Sequence[ObjectObservation]) -> str:
    return (
        ", ".join(
            f"{o.name} (size {'x'.join(f'{v:.3f}' for v in o.size)} m at {np.round(o.pose[:3], 3).tolist()})"
            for o in scene
        )
        or "none"
    )


def best_match(
    candidates: Sequence[Candidate],
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float = POSITION_TOLERANCE_M,
    n_nearest: int = 3,
    position_scale_m: float | None = None,
) -> MatchResult:
    """The best matching candidate; :class:`NoMatchError` naming the nearest ones when none matches."""
    scene = list(scene)
    fix = (
        "Place the objects as in the demonstrations, widen the tolerances (library.match tolerances), "
        "or teach this task (python -m lfd stage=learn)."
    )
    if not candidates:
        raise NoMatchError(
            f"No task matches the scene: expected at least one task in the library, received an "
            f"empty library (scene: {_scene_text(scene)}). Teach a task first (python -m lfd)."
        )
    if not scene:
        raise NoMatchError(
            f"No task matches the scene: expected perceived objects, received none. Check the "
            f"scene perception (scene.*) and that the objects are on the table. {fix}"
        )
    scores = score_candidates(
        candidates, scene, size_tolerance_m, position_tolerance_m, position_scale_m, explain=False
    )
    if not scores or not scores[0].matched:
        nearest = {(s.name, s.version) for s in sorted(scores, key=lambda s: s.cost)[:n_nearest]}
        near = score_candidates(
            [c for c in candidates if (c.name, c.version) in nearest],
            scene,
            size_tolerance_m,
            position_tolerance_m,
            position_scale_m,
        )
        near.sort(key=lambda s: s.cost)
        lines = "; ".join(f"{s.name!r} v{s.version}: " + ", ".join(s.differences) for s in near)
        raise NoMatchError(
            f"No task in the library matches the scene: expected every object of a task within "
            f"size_tolerance_m={size_tolerance_m:g} in size and position_tolerance_m={position_tolerance_m:g} "
            f"in position of a scene object, received scene {_scene_text(scene)}. Nearest candidates: {lines}. {fix}"
        )
    best = scores[0]
    return MatchResult(best.name, best.version, best.score, best.assignment, tuple(scores))


def match(
    library: TaskLibrary,
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float = POSITION_TOLERANCE_M,
) -> MatchResult:
    """The stored task of ``library`` whose objects match ``scene``, with its Task loaded (``loaded``).

    Raises :class:`lfd.errors.NoMatchError` naming the nearest candidates when none matches.
    """
    from dataclasses import replace

    result = best_match(library.candidates(), scene, size_tolerance_m, position_tolerance_m)
    loaded = library.get(result.task, result.version)
    stored = {o.name for o in loaded.objects}
    if set(result.assignment) != stored:  # the shapes table disagrees with the task's objects (edited by hand)
        from lfd.io.library_rows import damaged

        wrong = ValueError(
            f"its shapes name the labels {sorted(result.assignment)}, its objects {sorted(stored)}: expected the same"
        )
        raise damaged(library.path, "matching it", wrong, result.task, result.version)
    return replace(result, loaded=loaded)


def assign(
    task: Task,
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float = np.inf,
) -> dict[str, ObjectObservation]:
    """The perceived object behind every label of ``task`` (for the executors).

    Same assignment as matching, but by default without a position limit:
    an executor follows objects wherever they stand. Raises
    :class:`NoMatchError` when an object has no partner of its size.
    """
    cand = Candidate(task.name, task.version, distinct_objects(task.objects, task.labels))
    scale = position_tolerance_m if np.isfinite(position_tolerance_m) else POSITION_TOLERANCE_M
    result = best_match([cand], scene, size_tolerance_m, position_tolerance_m, position_scale_m=scale)
    by_name = {o.name: o for o in scene}
    return {label: by_name[name] for label, name in result.assignment.items()}
