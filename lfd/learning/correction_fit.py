"""Corrective demonstrations, part 2: align the correction, refit that segment, blend it in.

:func:`correct_task` turns a stored task and one corrective recording of one
action (:mod:`lfd.learning.correction`) into the next version of the task:

1. **Align.** The correction is DTW-aligned (the configured DTW backend, on the
   progress along the path) to the action's window of the stored trajectory;
   with a gripper event (grasp, release) the two sides of the event are aligned
   separately, so that the event lands on the stored action point. Each
   correction sample thereby gets a time on the stored time base: the task's
   timing and every action index stay as they are.
2. **Refit.** A GMM over [t, pose] of the aligned correction (the configured GMM
   backend, with as many components as the window's share of the arm's
   mixture, at least 2) and GMR on the window's times give the new segment.
3. **Blend.** The new segment replaces the old one with a minimum-jerk
   cross-fade of ``blend_s`` at each end: at the window's ends the result and
   its first two derivatives are the old trajectory's, so position, orientation
   and velocity are continuous. Outside the window nothing changes, bit for bit.

The arm's mixture keeps every component whose mean time lies outside the window
and takes the segment's components (with the replaced ones' share of the prior)
inside it. A grasp or release correction whose recording perceived the object
also updates the action point's gripper offset (the executors pin to it).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.geometry import flat_pose, min_jerk, relative
from lfd.learning.correction import Part, cut_part, window
from lfd.maths.gmr import learned_trajectory
from lfd.stages import DTW, GMM
from lfd.types import ArmModel, LearnedTrajectory, MixtureModel, Recording, Task

__all__ = ["BLEND_S", "progress", "align_to_window", "segment_components", "crossfade", "merge_mixture", "correct_task"]

#: Fewest components of a refitted segment (when the correction has 8 samples per component).
MIN_COMPONENTS = 8
#: Seconds of cross-fade at each end of the corrected window (at most a quarter of the window).
BLEND_S = 0.5


def _continuous(pose: np.ndarray, ref_q: np.ndarray) -> np.ndarray:
    out = np.array(pose, float)
    out[:, 3:] = quat.to_hemisphere(quat.make_continuous(quat.normalize(out[:, 3:])), ref_q)
    return out


def progress(pose: np.ndarray, metres_per_rad: float = 0.1) -> np.ndarray:
    """How far along its path each sample is, from 0 to 1, shape (n,): travelled distance, plus turning.

    Linear in the index where the poses do not move at all.
    """
    steps = np.linalg.norm(np.diff(pose[:, :3], axis=0), axis=1)
    steps = steps + metres_per_rad * np.radians(quat.angle_deg(pose[1:, 3:], pose[:-1, 3:]))
    total = float(steps.sum())
    if total <= 1e-9:
        return np.linspace(0.0, 1.0, len(pose))
    return np.concatenate([[0.0], np.cumsum(steps)]) / total


def align_to_window(
    part: np.ndarray, stored: np.ndarray, dtw: DTW, events: tuple[int, int] | None = None
) -> np.ndarray:
    """Where each correction sample falls on the stored window, as a fractional stored index.

    The two are aligned by DTW on their progress along the path (:func:`progress`), not on the poses:
    a correction differs in shape from what it corrects (that is its point), and a DTW on the poses
    would fold a raised carry onto the stored lift. On progress, the correction keeps its shape and
    takes the stored segment's timing; the teacher's pauses and speed changes are absorbed.

    Parameters
    ----------
    part : ndarray, shape (n, 7)
        The correction's poses, quaternions in the stored window's hemisphere.
    stored : ndarray, shape (m, 7)
        The window of the stored learned trajectory.
    dtw : DTW
        The backend whose ``path`` aligns them.
    events : (int, int), optional
        The gripper event's index in ``part`` and in ``stored``: both sides are aligned on their own.

    Returns
    -------
    ndarray, shape (n,)
        Non-decreasing, from 0 to m - 1 (the mean stored index matched to each correction sample).
    """
    if events is not None:
        (pe, se) = events
        head = align_to_window(part[: pe + 1], stored[: se + 1], dtw)
        tail = align_to_window(part[pe:], stored[se:], dtw) + se
        return np.concatenate([head[:-1], [float(se)], tail[1:]])
    a, b = progress(part)[:, None], progress(stored)[:, None]
    path = np.asarray(dtw.path(np.ascontiguousarray(a), np.ascontiguousarray(b)), dtype=np.int64)
    sums = np.bincount(path[:, 0], weights=path[:, 1], minlength=len(part))
    counts = np.bincount(path[:, 0], minlength=len(part))
    return _smooth_map(np.maximum.accumulate(sums / np.maximum(counts, 1)), len(stored))


def _smooth_map(where: np.ndarray, m: int, share: float = 0.05) -> np.ndarray:
    """The DTW map (n,) without its stair steps: Gaussian-smoothed over ``share`` of the samples, from 0 to m - 1.

    A stair step would pile correction samples onto one time, and GMR would turn the pile into a kink.
    """
    sigma = max(1.0, share * len(where))
    half = int(3 * sigma)
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    smooth = np.convolve(np.pad(where, (half, half), mode="edge"), kernel / kernel.sum(), mode="valid")
    smooth = np.maximum.accumulate(smooth)
    span = smooth[-1] - smooth[0]
    if span <= 0:
        return np.linspace(0.0, m - 1.0, len(where))
    return (smooth - smooth[0]) / span * (m - 1.0)


def segment_components(model: MixtureModel, t_lo: float, t_hi: float, t_span: float) -> int:
    """How many components the refitted segment gets: the window's share of the arm's mixture, at least 2."""
    share = (t_hi - t_lo) / max(t_span, 1e-12)
    return max(2, int(np.ceil(model.n_components * share)))


def crossfade(old: np.ndarray, new: np.ndarray, blend: int) -> tuple[np.ndarray, np.ndarray]:
    """Poses (m, 7) going from ``old`` to ``new`` and back over ``blend`` samples at each end; and the weight (m,).

    The weight is a minimum-jerk ramp: 0 at both ends with zero first and second derivatives.
    """
    m = len(old)
    j = np.arange(m, dtype=float)
    w = np.minimum(min_jerk(j / max(blend, 1)), min_jerk((m - 1 - j) / max(blend, 1)))
    out = (1.0 - w)[:, None] * old + w[:, None] * new
    q_new = new[:, 3:] * np.sign(np.sum(old[:, 3:] * new[:, 3:], axis=1, keepdims=True) + 1e-300)
    out[:, 3:] = quat.normalize((1.0 - w)[:, None] * old[:, 3:] + w[:, None] * q_new)
    return out, w


def merge_mixture(old: MixtureModel, segment: MixtureModel, t_lo: float, t_hi: float) -> MixtureModel:
    """``old`` with its components inside [t_lo, t_hi] (by mean time) replaced by ``segment``'s.

    The kept components are unchanged; the segment's share of the prior is that of the replaced
    ones (or the window's share of time when none was inside, after which all priors are renormalised).
    """
    inside = (old.means[:, 0] >= t_lo) & (old.means[:, 0] <= t_hi)
    share = float(old.priors[inside].sum())
    priors = segment.priors / segment.priors.sum() * (share if share > 0 else 1.0)
    kept = ~inside
    merged_priors = np.concatenate([old.priors[kept], priors])
    if share <= 0:
        span = float(old.means[:, 0].max() - old.means[:, 0].min()) or 1.0
        merged_priors[kept.sum() :] *= (t_hi - t_lo) / span
        merged_priors = merged_priors / merged_priors.sum()
    order = np.argsort(np.concatenate([old.means[kept, 0], segment.means[:, 0]]), kind="stable")
    means = np.concatenate([old.means[kept], segment.means])
    covs = np.concatenate([old.covariances[kept], segment.covariances])
    return MixtureModel(merged_priors[order], means[order], covs[order])


def _updated_point(task: Task, part: Part, event_pose: np.ndarray, correction: Recording) -> dict[str, Any]:
    """The action point fields a grasp / release correction changes (its gripper offset), if its object was seen."""
    name = task.labels.get(part.action.object_id, part.action.object_id)
    seen = {o.name: o for o in correction.objects}.get(name)
    if seen is None:
        return {}
    offset = relative(flat_pose(seen.pose), event_pose)
    return {"grasp_offset" if part.action.kind == "grasp" else "release_offset": offset}


def correct_task(
    task: Task,
    arm: str,
    action: str | int,
    correction: Recording,
    dtw: DTW,
    gmm: GMM,
    blend_s: float = BLEND_S,
    source: str = "",
) -> tuple[Task, dict[str, Any]]:
    """The next version of ``task`` with one action of ``arm`` replaced by ``correction`` (see module docstring).

    Returns
    -------
    task : Task
        Version 0 (the library numbers it); its provenance names the correction.
    record : dict
        What was corrected (JSON data): the action, the window, the components, the blend.
    """
    part = window(task, arm, action)
    if arm not in correction.arms:
        raise DataError(
            f"The correction {correction.name!r} holds no stream for the {arm} arm (it has {sorted(correction.arms)}): "
            f"expected a recording of the {arm} arm's {part.action.kind}. Record that arm, or set correct.arm."
        )
    stream, event = cut_part(correction.arms[arm], task, part, repr(correction.name))
    old = task.arms[arm]
    traj = old.trajectory
    stored = traj.pose[part.lo : part.hi + 1]
    pose = _continuous(stream.pose, stored[0, 3:])
    events = None if event is None else (event, part.event - part.lo)  # type: ignore[operator]
    where = align_to_window(pose, stored, dtw, events)
    t_win = traj.t[part.lo : part.hi + 1]
    t_part = np.interp(where, np.arange(len(t_win)), t_win)
    k = segment_components(old.model, float(t_win[0]), float(t_win[-1]), float(traj.t[-1] - traj.t[0]))
    k = min(max(k, MIN_COMPONENTS), max(2, len(pose) // 8))
    fitter = type(gmm)(**{**gmm.get_params(), "n_components": k})
    fitter.fit(np.column_stack([t_part, pose]))
    segment = fitter.model_
    fresh = learned_trajectory(segment, t_win)
    dt = float(np.median(np.diff(traj.t))) if len(traj.t) > 1 else 1.0
    blend = int(min(max(round(blend_s / dt), 1), max((part.hi - part.lo) // 4, 1)))
    poses, w = crossfade(stored, fresh.pose, blend)
    new_pose = traj.pose.copy()
    new_pose[part.lo : part.hi + 1] = poses
    new_cov = traj.covariance.copy()
    new_cov[part.lo : part.hi + 1] = (1.0 - w)[:, None, None] * traj.covariance[part.lo : part.hi + 1] + w[
        :, None, None
    ] * fresh.covariance
    model = merge_mixture(old.model, segment, float(t_win[0]), float(t_win[-1]))
    arms = dict(task.arms)
    arms[arm] = ArmModel(model, LearnedTrajectory(traj.t, new_pose, new_cov))
    points = dict(task.action_points)
    changed: dict[str, Any] = {}
    if event is not None:
        changed = _updated_point(task, part, stream.pose[event], correction)
        points[arm] = tuple(
            dataclasses.replace(p, **changed) if part.event in (p.grasp, p.release) else p
            for p in task.action_points.get(arm, ())
        )
    record = {
        "of_version": task.version,
        "arm": arm,
        "action": {"index": part.index, "kind": part.action.kind, "object": part.action.object_id},
        "window": [part.lo, part.hi],
        "window_s": [float(t_win[0]), float(t_win[-1])],
        "recording": correction.name,
        "source": source,
        "samples": len(pose),
        "n_components": int(segment.n_components),
        "blend_samples": blend,
        "max_change_m": float(np.linalg.norm(new_pose[:, :3] - traj.pose[:, :3], axis=1).max()),
        "updated_offsets": sorted(changed),
    }
    provenance = {**task.provenance, "correction": record}
    provenance["corrections"] = [*task.provenance.get("corrections", []), record]
    new = dataclasses.replace(task, arms=arms, action_points=points, provenance=provenance, version=0)
    return new, record
