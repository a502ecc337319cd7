"""The quality report's flags: which mistake a person made, where, and what to show again.

:func:`arm_flags` judges every demonstration of one arm against the others
(:func:`lfd.learning.quality_align.align`: offsets removed, DTW to the reference, a median
consensus) and returns per demonstration a list of flags ``{kind, start_s, end_s, size}``:

===========  =================================================================  ==========
kind         what                                                               size
===========  =================================================================  ==========
detour       a local excursion from the others' path (a few cm)                 m (peak)
pause        standing still where the others move                               s (longer than the others stand there)
wobble       high-frequency energy above the others'                            m (amplitude)
overshoot    going on past where the others stop at the end of an action, back  m (peak)
regrasp      the gripper opened and closed again where the others keep it       s (open)
===========  =================================================================  ==========

``start_s`` and ``end_s`` are on the demonstration's own clock, from its first sample (a regrasp's
window runs from the grasp that was let go to the new one).
:func:`show_again` says it in words: "recording 3, left arm: show again from 4.2 s to 5.1 s
(a pause of 0.9 s where the others move)".
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.learning.quality_align import Aligned, align
from lfd.learning.quality_motion import (
    Candidate,
    amplitudes,
    detours,
    excursions,
    overshoots,
    past_ends,
    pauses,
    runs,
    wobbles,
)
from lfd.stages import DTW

__all__ = ["KINDS", "arm_flags", "regrasps", "show_again"]

KINDS = ("detour", "pause", "wobble", "overshoot", "regrasp")
#: a flag of another kind that overlaps a regrasp (widened by this, s) is the regrasp's doing
_REGRASP_MARGIN_S = 0.5


def regrasps(al: Aligned, grippers: Sequence[np.ndarray], i: int) -> list[Candidate]:
    """Demonstration i's gripper openings between two grasps where the others keep gripping (their median share of
    closed samples over the matched reference samples is at least a half), or, when it grasps more often than the
    others' median, its opening where the others grip most."""
    g = np.asarray(grippers[i], bool)
    closes = [int(np.sum(~np.asarray(x, bool)[:-1] & np.asarray(x, bool)[1:])) for x in grippers]
    others_closes = float(np.median([c for j, c in enumerate(closes) if j != i])) if len(closes) > 1 else 0.0
    gaps = [(lo, hi) for lo, hi in runs(~g) if lo > 0 and hi < len(g) - 1]
    held: list[float] = []
    mine = al.paths[i]
    for lo, hi in gaps:
        ks = mine[(mine[:, 1] >= lo) & (mine[:, 1] <= hi), 0]
        shares = []
        for j, path in enumerate(al.paths):
            if j != i:
                own = np.unique(path[(path[:, 0] >= ks.min()) & (path[:, 0] <= ks.max()), 1])
                shares.append(float(np.mean(np.asarray(grippers[j], bool)[own])) if len(own) else 0.0)
        held.append(float(np.median(shares)) if shares else 0.0)
    chosen = {k for k, share in enumerate(held) if share >= 0.5}
    if closes[i] > others_closes and gaps and not chosen:
        chosen = {int(np.argmax(held))}
    t = al.t[i]
    out = []
    for k in sorted(chosen):
        lo, hi = gaps[k]
        grasped = np.flatnonzero(~g[:lo])  # the window starts at the grasp that was let go
        start = int(grasped[-1]) + 1 if len(grasped) else 0
        out.append(("regrasp", start, hi + 1, float(t[hi] - t[lo]) + _dt(t)))
    return out


def _dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if len(t) > 1 else 0.0


def _actions(gripper: np.ndarray) -> list[tuple[int, int]]:
    """The reference's actions: index ranges between gripper switches (and the ends)."""
    switches = np.flatnonzero(np.diff(np.asarray(gripper, bool).astype(np.int8))) + 1
    bounds = [0, *switches.tolist(), len(gripper)]
    return [(lo, hi - 1) for lo, hi in itertools.pairwise(bounds) if hi - 1 > lo]


def _overlaps(a: dict[str, Any], b: dict[str, Any], margin: float = 0.0) -> bool:
    return bool(a["start_s"] <= b["end_s"] + margin and b["start_s"] <= a["end_s"] + margin)


def arm_flags(
    t: Sequence[np.ndarray],
    poses: Sequence[np.ndarray],
    grippers: Sequence[np.ndarray],
    dtw: DTW,
    reference: int | None = None,
) -> list[list[dict[str, Any]]]:
    """Per demonstration of one arm: its flags ``{kind, start_s, end_s, size}`` (see the module docstring).

    Parameters
    ----------
    t : sequence of ndarray, shape (n_i,)
    poses : sequence of ndarray, shape (n_i, >= 3)
        Positions first (m).
    grippers : sequence of ndarray of bool, shape (n_i,)
    dtw : DTW
    reference : int, optional
        The demonstration whose clock the consensus runs on (see :func:`align`).

    Returns
    -------
    list of list of dict
        In the order of ``t``, each list sorted by ``start_s``. Fewer than 3 demonstrations: no flags (two
        cannot outvote each other).
    """
    if len(t) < 3:
        return [[] for _ in t]
    al = align(t, [np.asarray(p, float)[:, :3] for p in poses], dtw, reference)
    actions = _actions(np.asarray(grippers[al.reference], bool))
    exc, amp, past = excursions(al), amplitudes(al), past_ends(al, list(grippers))
    out = []
    for i, ti in enumerate(al.t):
        found = [
            *regrasps(al, grippers, i),
            *wobbles(al, i, amp),
            *overshoots(al, i, past, exc),
            *detours(al, i, actions, exc),
            *pauses(al, i),
        ]
        flags = [
            {"kind": kind, "start_s": round(float(ti[lo]), 2), "end_s": round(float(ti[hi]), 2), "size": size}
            for kind, lo, hi, size in found
        ]
        out.append(sorted(_explained(flags), key=lambda f: (f["start_s"], KINDS.index(f["kind"]))))
    return out


def _length(f: dict[str, Any]) -> float:
    return float(f["end_s"] - f["start_s"])


def _explained(flags: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Keep one name per mistake: a regrasp explains the pause and the excursion around it; where a wobble and an
    excursion overlap, the longer names it (a shaking stretch with yanks in it; an overshoot's sharp turn back)."""
    grasp = [f for f in flags if f["kind"] == "regrasp"]
    kept = [f for f in flags if f["kind"] == "regrasp" or not any(_overlaps(f, g, _REGRASP_MARGIN_S) for g in grasp)]
    moves = ("detour", "overshoot")
    kept = [
        f
        for f in kept
        if not any(
            _overlaps(f, g) and _length(g) > _length(f)
            for g in kept
            if (f["kind"] == "wobble" and g["kind"] in moves) or (f["kind"] in moves and g["kind"] == "wobble")
        )
    ]
    # an excursion that overlaps an overshoot is that overshoot (seen on the consensus and on its own path)
    past = [g for g in kept if g["kind"] == "overshoot"]
    kept = [f for f in kept if f["kind"] != "detour" or not any(_overlaps(f, g) for g in past)]
    merged: list[dict[str, Any]] = []
    for f in sorted(kept, key=lambda f: (KINDS.index(f["kind"]), f["start_s"])):
        last = merged[-1] if merged else None
        if last is not None and last["kind"] == f["kind"] and _overlaps(last, f):
            last.update(end_s=max(last["end_s"], f["end_s"]), size=max(last["size"], f["size"]))
        else:
            merged.append(dict(f))
    return merged


def show_again(recording: str, arm: str, flag: dict[str, Any]) -> str:
    """One line a teacher can act on, e.g. "demo3, left arm: show again from 4.2 s to 5.1 s (a pause of 0.9 s ...)"."""
    size = float(flag["size"])
    what = {
        "detour": f"a detour of {size * 100:.0f} cm from the others' path",
        "pause": f"a pause of {size:.1f} s where the others move",
        "wobble": f"a wobble of {size * 1000:.0f} mm, more than the others'",
        "overshoot": f"an overshoot of {size * 100:.0f} cm past where the others stop, and back",
        "regrasp": f"the gripper let go for {size:.1f} s and grasped again",
    }[flag["kind"]]
    return f"{recording}, {arm} arm: show again from {flag['start_s']:.1f} s to {flag['end_s']:.1f} s ({what})"
