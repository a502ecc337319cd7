"""Which stored task does the perceived scene show? (paper section 4, and beyond it)

A task is recognised by its objects' sizes and how they stand to each other,
wherever the boxes are. Several labels may name one perceived object (C is
``left_place_1`` and ``right_place_1``); matching works on the *distinct*
objects (:func:`lfd.geometry.distinct_objects`).

For one candidate task, every distinct object is paired with one scene object
by an optimal assignment (``scipy.optimize.linear_sum_assignment``) on the cost

    cost(o, s) = 0.5 * size_diff(o, s) / size_tolerance_m
               + 0.5 * min(position_diff(o, s) / position_scale_m, 1)

where ``size_diff`` is the largest difference of the box dimensions (the two
horizontal sides are compared sorted, since a box turned a quarter turn is the
same box; boxes are upright) and ``position_diff`` the distance between the
box centres in metres. A candidate matches when

1. every one of its objects has a partner within ``size_tolerance_m``;
2. the partners stand in the demonstrated relations (which box stands on or
   beside which: :mod:`lfd.online.relations`), a graph that a rigid move of the
   whole scene leaves as it is;
3. (only where asked) every partner is within ``position_tolerance_m``: by
   default the position is a score, not a gate;

and it is refused, with the reason, where the scene is beyond its reach: the
robot's workspace, or farther from the demonstrated places than a stated
margin (:mod:`lfd.online.reach`).

Score (in [0, 1]): ``(1 - mean cost of the pairs) * k / n``, with ``k`` the
task's distinct objects and ``n`` the scene's objects. 1 is a scene exactly as
demonstrated; moved boxes lower it (a box ``position_scale_m`` away costs as
much as a size at its tolerance); extra scene objects that the task does not
explain lower it too (so the task that explains the whole scene wins).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from lfd.errors import NoMatchError
from lfd.geometry import distinct_objects
from lfd.online import reach, relations
from lfd.online.match_text import describe, differences, match_why, refusal, scene_text
from lfd.types import Candidate, CandidateScore, MatchResult, ObjectObservation, Task

if TYPE_CHECKING:
    from lfd.io.library import TaskLibrary

__all__ = [
    "SIZE_TOLERANCE_M",
    "POSITION_TOLERANCE_M",
    "POSITION_SCALE_M",
    "size_difference",
    "score_candidates",
    "best_match",
    "match",
    "assign",
]

SIZE_TOLERANCE_M = 0.01
#: the position scale of :func:`assign` (which box of equal size is which), and an optional gate of matching
POSITION_TOLERANCE_M = 0.10
#: the pose distance (m) at which a box's position costs as much as a size at its tolerance
POSITION_SCALE_M = 0.5
_INFEASIBLE = 1e3  # added to a pair's cost so that the assignment prefers fitting pairs


def size_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest box-dimension difference between sizes (..., 3) and (..., 3), sides sorted."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    sa = np.concatenate([np.sort(a[..., :2], axis=-1), a[..., 2:]], axis=-1)
    sb = np.concatenate([np.sort(b[..., :2], axis=-1), b[..., 2:]], axis=-1)
    return np.abs(sa - sb).max(axis=-1)


def score_candidates(
    candidates: Sequence[Candidate],
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float | None = None,
    position_scale_m: float = POSITION_SCALE_M,
    explain: bool = True,
    compare_relations: bool = True,
    workspace: Mapping[str, Mapping[str, Any]] | None = None,
    margin_m: float | None = reach.EXTRAPOLATION_MARGIN_M,
) -> list[CandidateScore]:
    """Score every candidate against the scene (see module docstring); best first.

    ``position_tolerance_m`` None: no gate on position. ``compare_relations``
    False skips the relation graph (:func:`assign`). ``workspace`` and
    ``margin_m`` are the refusals' limits (:func:`lfd.online.reach.refusals`;
    None skips each). ``explain=False`` skips the text of the size and position
    differences (the library explains only the nearest candidates).
    """
    from scipy.optimize import linear_sum_assignment

    scene = list(scene)
    n = len(scene)
    candidates = [c for c in candidates if c.objects]
    if n == 0 or not candidates:
        return []
    gate = np.inf if position_tolerance_m is None else position_tolerance_m
    s_pos = np.array([o.pose[:3] for o in scene])
    s_size = np.array([o.size for o in scene])
    # One vectorised cost block for all stored objects of all candidates, then one assignment per candidate.
    stored = [obj for c in candidates for obj in c.objects]
    o_pos = np.array([o.position for o in stored]).reshape(-1, 3)
    o_size = np.array([o.size for o in stored]).reshape(-1, 3)
    dsize = size_difference(o_size[:, None, :], s_size[None, :, :])
    dpos = np.linalg.norm(o_pos[:, None, :] - s_pos[None, :, :], axis=-1)
    fits = (dsize <= size_tolerance_m) & (dpos <= gate)
    # The assignment sees the whole distance (ties of equal sizes broken by it); the score caps it at 1.
    penalised = 0.5 * dsize / size_tolerance_m + 0.5 * dpos / position_scale_m + _INFEASIBLE * ~fits
    cost = 0.5 * dsize / size_tolerance_m + 0.5 * np.minimum(dpos / position_scale_m, 1.0)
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
    fitted = (misfits == 0) & (assigned == counts)
    scores = np.where(fitted, np.clip(1.0 - mean_cost, 0.0, None) * counts / np.maximum(n, counts), 0.0)
    # Relations and reach, best score first; without ``explain`` only until one candidate passes (a library
    # of thousands of tasks of the same boxes: the rest cannot win).
    checked: dict[int, tuple[list[str], list[str]]] = {}
    for i in np.argsort(-scores, kind="stable"):
        if fitted[i]:
            r, c = pairs[i]
            objs, seen = [candidates[i].objects[a] for a in r], [scene[j] for j in c]
            diffs = (
                relations.relation_differences(
                    np.array([o.position for o in objs]),
                    np.array([o.size for o in objs]),
                    s_pos[c],
                    s_size[c],
                    [describe(o) for o in objs],
                    [o.name for o in seen],
                )
                if compare_relations
                else []
            )
            checked[i] = (diffs, [] if diffs else reach.refusals(objs, seen, workspace, margin_m))
            if not explain and checked[i] == ([], []):
                break
    out = []
    for i, cand in enumerate(candidates):
        r, c = pairs[i]
        assignment = {label: scene[j].name for a, j in zip(r, c) for label in cand.objects[a].labels}
        diffs, refused = checked.get(i, ([], []))
        if fitted[i] and i not in checked:
            diffs = ["relations not compared: a task with a higher score matched"]
        elif not fitted[i] and explain:
            block = slice(first[i], first[i] + counts[i])
            diffs = differences(cand, scene, r, c, dsize[block], dpos[block], fits[block], size_tolerance_m, gate)
        matched = bool(fitted[i]) and not diffs and not refused
        out.append(
            CandidateScore(
                cand.name,
                cand.version,
                matched,
                float(scores[i]) if matched else 0.0,
                float(mean_cost[i]),
                assignment,
                tuple(diffs),
                tuple(refused),
            )
        )
    out.sort(key=lambda s: (not s.matched, -s.score, s.cost, s.name, -s.version))
    return out


def best_match(
    candidates: Sequence[Candidate],
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float | None = None,
    n_nearest: int = 3,
    position_scale_m: float = POSITION_SCALE_M,
    compare_relations: bool = True,
    workspace: Mapping[str, Mapping[str, Any]] | None = None,
    margin_m: float | None = reach.EXTRAPOLATION_MARGIN_M,
) -> MatchResult:
    """The best matching candidate; :class:`NoMatchError` naming the nearest ones, or the refusal, when none matches.

    Parameters as :func:`score_candidates`. The result's ``why`` (and the
    error's) says what was compared and, for a refusal, why.
    """
    scene = list(scene)
    fix = (
        "Place the objects as in the demonstrations (the same boxes, standing on or beside each other as "
        "then; anywhere the robot reaches), or teach this task (python -m lfd stage=learn)."
    )
    if not candidates:
        raise NoMatchError(
            f"No task matches the scene: expected at least one task in the library, received an "
            f"empty library (scene: {scene_text(scene)}). Teach a task first (python -m lfd)."
        )
    if not scene:
        raise NoMatchError(
            f"No task matches the scene: expected perceived objects, received none. Check the "
            f"scene perception (scene.*) and that the objects are on the table. {fix}"
        )
    limits = dict(compare_relations=compare_relations, workspace=workspace, margin_m=margin_m)
    args = (size_tolerance_m, position_tolerance_m, position_scale_m)
    scores = score_candidates(candidates, scene, *args, explain=False, **limits)  # type: ignore[arg-type]
    if scores and scores[0].matched:
        best = scores[0]
        why = match_why(best, candidates, scene, size_tolerance_m, position_tolerance_m, workspace, margin_m)
        return MatchResult(best.name, best.version, best.score, best.assignment, tuple(scores), why)
    refused = [s for s in scores if s.refused]
    if refused:
        raise refusal(
            refused[:n_nearest], len(refused), scene, reach.EXTRAPOLATION_MARGIN_M if margin_m is None else margin_m
        )
    nearest = {(s.name, s.version) for s in sorted(scores, key=lambda s: s.cost)[:n_nearest]}
    near = score_candidates(
        [c for c in candidates if (c.name, c.version) in nearest],
        scene,
        *args,
        **limits,  # type: ignore[arg-type]
    )
    near.sort(key=lambda s: s.cost)
    lines = "; ".join(f"{s.name!r} v{s.version}: " + ", ".join(s.differences) for s in near)
    gate = "" if position_tolerance_m is None else f" and position_tolerance_m={position_tolerance_m:g} in position"
    why = (
        f"no match: compared the objects' sizes (size_tolerance_m={size_tolerance_m:g}){gate}"
        + (" and their relations (which stands on or beside which)" if compare_relations else "")
        + f"; nearest candidates: {lines}"
    )
    raise NoMatchError(
        f"No task in the library matches the scene: expected every object of a task within "
        f"size_tolerance_m={size_tolerance_m:g} in size{gate} of a scene object"
        + (", standing on or beside each other as in the demonstrations" if compare_relations else "")
        + f", received scene {scene_text(scene)}. Nearest candidates: {lines}. {fix}",
        why,
    )


def match(
    library: TaskLibrary,
    scene: Sequence[ObjectObservation],
    size_tolerance_m: float = SIZE_TOLERANCE_M,
    position_tolerance_m: float | None = None,
    workspace: Mapping[str, Mapping[str, Any]] | None = None,
    margin_m: float | None = reach.EXTRAPOLATION_MARGIN_M,
) -> MatchResult:
    """The stored task of ``library`` whose objects match ``scene``, with its Task loaded (``loaded``).

    Raises :class:`lfd.errors.NoMatchError` naming the nearest candidates when none matches, or why
    the scene is refused (``workspace``: the executor's, :meth:`lfd.stages.Executor.workspace`).
    """
    from dataclasses import replace

    result = best_match(
        library.candidates(), scene, size_tolerance_m, position_tolerance_m, workspace=workspace, margin_m=margin_m
    )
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
    position_tolerance_m: float | None = None,
) -> dict[str, ObjectObservation]:
    """The perceived object behind every label of ``task`` (for the executors).

    Same assignment as matching (position only breaks ties between boxes of one
    size, on the scale :data:`POSITION_TOLERANCE_M`), without the relations and
    the refusals: an executor follows objects wherever they stand. Raises
    :class:`NoMatchError` when an object has no partner of its size.
    """
    cand = Candidate(task.name, task.version, distinct_objects(task.objects, task.labels))
    gate = None if position_tolerance_m is None or not np.isfinite(position_tolerance_m) else position_tolerance_m
    result = best_match(
        [cand], scene, size_tolerance_m, gate, position_scale_m=gate or POSITION_TOLERANCE_M,
        compare_relations=False, margin_m=None,
    )  # fmt: skip
    by_name = {o.name: o for o in scene}
    return {label: by_name[name] for label, name in result.assignment.items()}
