"""A demonstration quality report: which recording was selected, which was not and why, and where each one
strays from the reference, in words a teacher can act on.

For every recording and arm (:func:`quality_report`):

- ``rank``: its place under eq. 1-2 (1 = the smallest sum of DTW distances to all others: the
  reference), and ``distance``: its summed per-dimension DTW distance to the reference (eq. 2);
- ``selected`` and ``why``;
- ``worst_window_s``: along the multi-dimensional DTW path to the reference, the stretch of the
  recording's own time where its position strays most from the reference (the deviation smoothed
  over ``smooth_s``; the stretch where it stays above half its peak), with ``worst_deviation_m``,
  ``worst_axis`` and ``worst_phase`` (approach, carry or retreat, from the recording's gripper);
- ``suggestion``: "show the carry of the left arm again, 3.2-4.8 s: it passes 6 cm higher than the
  reference" when the deviation exceeds ``flag_m``, else that nothing needs redoing;
- ``flags``: the mistakes found by judging it against all the others, offsets removed
  (:mod:`lfd.learning.quality_flags`: ``{kind, start_s, end_s, size}``, kind among detour, pause,
  wobble, overshoot, regrasp), and ``show_again``: one line per flag, "demo3, left arm: show again
  from 4.2 s to 5.1 s (a pause of 0.9 s where the others move)".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd.learning.quality_flags import arm_flags, show_again
from lfd.stages import DTW
from lfd.types import ArmResult, Quality, Recording

__all__ = ["FLAG_M", "SPREAD", "ROUGH_SPREAD", "SMOOTH_S", "deviation", "quality_report", "assess"]

#: a recording straying more than this (m) from the reference, and more than SPREAD times the arm's
#: typical (median) worst deviation, gets a suggestion to show that part again: teachers' habits differ by
#: a few centimetres, a mistake stands out against them
FLAG_M = 0.05
SPREAD = 2.0
#: a roughness peak (the smoothed second difference of the position) beyond this many times the arm's median
ROUGH_SPREAD = 3.0
#: the deviation along the DTW path is smoothed over this long (s) before its peak is taken
SMOOTH_S = 0.3
_AXES = {0: ("further forward", "further back"), 1: ("more to the left", "more to the right"), 2: ("higher", "lower")}


def deviation(reference: np.ndarray, other: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sample of ``other`` (m,): the mean position offset (m, 3) from the reference samples matched to it."""
    sums = np.zeros((len(other), 3))
    np.add.at(sums, path[:, 1], other[path[:, 1], :3] - reference[path[:, 0], :3])
    counts = np.bincount(path[:, 1], minlength=len(other))[:, None]
    offset = sums / np.maximum(counts, 1)
    return np.linalg.norm(offset, axis=1), offset


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return x
    kernel = np.ones(n) / n
    return np.convolve(np.pad(x, (n // 2, n - 1 - n // 2), mode="edge"), kernel, mode="valid")


def _phase(gripper: np.ndarray, k: int) -> str:
    closes = np.flatnonzero(~gripper[:-1] & gripper[1:]) + 1
    opens = np.flatnonzero(gripper[:-1] & ~gripper[1:]) + 1
    if gripper[k]:
        return "carry"
    if len(opens) and k >= opens[-1]:
        return "retreat"
    return "approach" if (len(closes) and k < closes[0]) or not len(closes) else "move between grasps"


def _worst(t: np.ndarray, dev: np.ndarray, offset: np.ndarray, smooth_s: float) -> tuple[int, int, int]:
    """The peak sample and the stretch [lo, hi] around it where the smoothed deviation stays above half the peak."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    smooth = _smooth(dev, max(int(round(smooth_s / dt)), 1))
    peak = int(np.argmax(smooth))
    above = smooth >= 0.5 * smooth[peak]
    lo, hi = peak, peak
    while lo > 0 and above[lo - 1]:
        lo -= 1
    while hi < len(t) - 1 and above[hi + 1]:
        hi += 1
    return peak, lo, hi


def quality_report(
    recordings: Sequence[Recording],
    results: dict[str, ArmResult],
    series: dict[str, list[np.ndarray]],
    dtw: DTW,
    flag_m: float = FLAG_M,
    smooth_s: float = SMOOTH_S,
) -> dict[str, dict[str, dict[str, Any]]]:
    """``{recording name: {arm: entry}}`` (see the module docstring).

    Parameters
    ----------
    series : dict of arm to list of ndarray, shape (n_i, 7)
        The prepared poses the arm's selection ran on, in the order of ``results[arm].recording_ids``.
    """
    report: dict[str, dict[str, dict[str, Any]]] = {}
    for arm, res in results.items():
        sel = res.selection
        dims = list(sel.dims)
        total = sel.distances[:, :, dims].sum(axis=2)
        order = np.argsort(sel.similarity, kind="stable")
        ref_series = series[arm][sel.reference]
        partner_distance = float(total[sel.reference, sel.partners[0]])
        for i, load_index in enumerate(res.recording_ids):
            rec = recordings[load_index]
            name = rec.name or f"recording {load_index}"
            stream = rec.arms[arm]
            dist = float(total[sel.reference, i])
            rank = int(np.flatnonzero(order == i)[0]) + 1
            if i == sel.reference:
                why = "the reference: the smallest sum of DTW distances to all the others (eq. 1-2)"
            elif i in sel.partners:
                why = f"among the {len(sel.partners)} nearest to the reference (DTW distance {dist:.3g})"
            else:
                ratio = dist / partner_distance if partner_distance > 0 else float("inf")
                why = (
                    f"not selected: rank {rank} of {len(order)}, {ratio:.1f}x the selected partner's distance "
                    "to the reference"
                )
            entry: dict[str, Any] = {"rank": rank, "distance": dist, "selected": i in sel.selected, "why": why}
            entry["_grip"] = _regrasps(stream)
            entry["_rough"] = _roughness(stream, smooth_s)
            if i == sel.reference:
                entry.update(worst_window_s=None, worst_deviation_m=0.0, suggestion="nothing to redo (the reference)")
            else:
                path = np.asarray(dtw.path(ref_series[:, dims], series[arm][i][:, dims]), dtype=np.int64)
                dev, offset = deviation(ref_series, series[arm][i], path)
                t = stream.t - stream.t[0]
                peak, lo, hi = _worst(t, dev, offset, smooth_s)
                mean = offset[lo : hi + 1].mean(axis=0)
                axis = int(np.argmax(np.abs(mean)))
                words = _AXES[axis][0 if mean[axis] > 0 else 1]
                phase = _phase(np.asarray(stream.gripper, bool), peak)
                far = float(dev[lo : hi + 1].max())
                entry.update(
                    worst_window_s=[round(float(t[lo]), 2), round(float(t[hi]), 2)],
                    worst_deviation_m=far,
                    worst_axis="xyz"[axis],
                    worst_phase=phase,
                )
                entry["_words"] = (phase, float(abs(mean[axis])), words, float(t[lo]), float(t[hi]))
            report.setdefault(name, {})[arm] = entry
        _suggest([arms[arm] for arms in report.values() if arm in arms], arm, flag_m)
        _add_flags(report, recordings, res, arm, dtw)
    return report


def _add_flags(
    report: dict[str, dict[str, dict[str, Any]]], recordings: Sequence[Recording], res: ArmResult, arm: str, dtw: DTW
) -> None:
    """``flags`` and ``show_again`` per entry (:mod:`lfd.learning.quality_flags`), on the recorded positions."""
    streams = [recordings[k].arms[arm] for k in res.recording_ids]
    names = [recordings[k].name or f"recording {k}" for k in res.recording_ids]
    found = arm_flags([s.t for s in streams], [s.pose for s in streams], [s.gripper for s in streams], dtw)
    for name, flags in zip(names, found):
        report[name][arm]["flags"] = flags
        report[name][arm]["show_again"] = [show_again(name, arm, f) for f in flags]


def _regrasps(stream: Any) -> tuple[int, float]:
    """How often the gripper closes, and when it closes for the second time (s; nan when it does not)."""
    g = np.asarray(stream.gripper, bool)
    closes = np.flatnonzero(~g[:-1] & g[1:]) + 1
    t = stream.t - stream.t[0]
    return len(closes), float(t[closes[1]]) if len(closes) > 1 else float("nan")


def _roughness(stream: Any, smooth_s: float) -> tuple[float, float, float]:
    """The peak of the position's second difference (m per sample^2), smoothed; and the window (s) around it."""
    p = np.asarray(stream.pose[:, :3], float)
    t = stream.t - stream.t[0]
    if len(p) < 5:
        return 0.0, 0.0, 0.0
    second = np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=1)
    dt = float(np.median(np.diff(t)))
    smooth = np.sqrt(_smooth(second**2, max(int(round(smooth_s / dt)), 1)))
    peak = int(np.argmax(smooth))
    above = np.flatnonzero(smooth >= 0.5 * smooth[peak])
    return float(smooth[peak]), float(t[above[0] + 1]), float(t[above[-1] + 1])


def _suggest(entries: list[dict[str, Any]], arm: str, flag_m: float) -> None:
    """A suggestion per entry, by the first that applies: the gripper let go and grasped again (more closes than
    the arm's median); the hand shook (a roughness peak beyond ROUGH_SPREAD times the median's); a stretch off the
    reference by more than ``flag_m`` and SPREAD times the arm's median worst deviation."""
    worst = [e["worst_deviation_m"] for e in entries if "_words" in e]
    typical = float(np.median(worst)) if worst else 0.0
    limit = max(flag_m, SPREAD * typical)
    closes = float(np.median([e["_grip"][0] for e in entries]))
    rough = float(np.median([e["_rough"][0] for e in entries]))
    for e in entries:
        (n_closes, again), (peak, r_lo, r_hi) = e.pop("_grip"), e.pop("_rough")
        if n_closes > closes:
            e["suggestion"] = (
                f"show the grasp of the {arm} arm again: the gripper let go and grasped again at {again:.1f} s "
                f"({n_closes} grasps, the others {closes:.0f})"
            )
            e.pop("_words", None)
            continue
        if rough > 0 and peak > ROUGH_SPREAD * rough:
            e["suggestion"] = (
                f"show the {arm} arm's motion again, {r_lo:.1f}-{r_hi:.1f} s, more steadily: it shakes "
                f"{peak / rough:.0f}x as much as the others"
            )
            e.pop("_words", None)
            continue
        if "_words" not in e:
            continue
        phase, offset, words, lo, hi = e.pop("_words")
        far = e["worst_deviation_m"]
        e["flag_limit_m"] = limit
        if far > limit:
            e["suggestion"] = (
                f"show the {phase} of the {arm} arm again, {lo:.1f}-{hi:.1f} s: it passes "
                f"{offset * 100:.0f} cm {words} than the reference (at most {far * 100:.0f} cm off)"
            )
        else:
            e["suggestion"] = f"nothing to redo: within {far * 100:.1f} cm of the reference"


def assess(recordings: Sequence[Recording], results: dict[str, ArmResult], dtw: DTW) -> Quality:
    """Step ``quality``: :func:`quality_report` on the poses the selection ran on (prepared again, identically)."""
    from lfd.checks import streams_for_arm
    from lfd.learning.poses import prepare_poses

    series = {
        arm: prepare_poses([s.pose for s in streams_for_arm(recordings, arm)], f"arm {arm!r}", report=False)
        for arm in results
    }
    return Quality(quality_report(recordings, results, series, dtw))
