"""The offline learning phase as plain functions of their inputs (kedro style).

Each step runs inside :func:`run_stage`, which calls the observer hooks
(``lfd_stage_start`` / ``_end`` / ``_error``): the MCAP run log, the progress
display and anything a third-party plugin adds see every input and output
without the stages knowing about them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfd import gmr as gmr_maths
from lfd import quaternion as quat
from lfd.stages import DTW, GMM, Compute, Segmenter, Selector
from lfd.types import ARMS, ArmResult, LearnedTrajectory, Recording, Selection
from lfd.validation import check_recordings, streams_for_arm


@dataclass
class LearningStages:
    """The configured stage objects the learning phase needs."""

    dtw: DTW
    compute: Compute
    selector: Selector
    gmm: GMM
    segmenter: Segmenter | None = None


def run_stage(hook: Any, name: str, inputs: dict[str, Any], fn: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """Run ``fn`` as pipeline stage ``name``, announcing it to the observer hooks."""
    if hook is not None:
        hook.lfd_stage_start(stage=name, inputs=inputs)
    try:
        outputs = fn()
    except BaseException as exc:
        if hook is not None:
            hook.lfd_stage_error(stage=name, inputs=inputs, error=exc)
        raise
    if hook is not None:
        hook.lfd_stage_end(stage=name, inputs=inputs, outputs=outputs)
    return outputs


def prepare_poses(poses: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Make quaternions sign-continuous in each series and put all series in one hemisphere.

    ``q`` and ``-q`` are the same rotation, but not the same numbers: without
    this, DTW and the GMM would see jumps that no teacher made. The hemisphere
    is that of the first series' first sample; the selected reference and its
    partner therefore share it too.

    Parameters
    ----------
    poses : list of ndarray, shape (n_i, 7)

    Returns
    -------
    list of ndarray, shape (n_i, 7)
    """
    out = []
    anchor = None
    for pose in poses:
        q = quat.make_continuous(quat.normalize(pose[:, 3:]))
        anchor = q[0] if anchor is None else anchor
        out.append(np.concatenate([pose[:, :3], quat.to_hemisphere(q, anchor)], axis=1))
    return out


def reproduction_error(selection: Selection, trajectory_at: Callable[[np.ndarray], np.ndarray]) -> tuple[float, float]:
    """RMSE of the learned trajectory against the aligned demonstrations.

    Returns
    -------
    rmse_position_m : float
    rmse_orientation_deg : float
    """
    learned = trajectory_at(selection.t)  # (P, 7)
    demos = selection.aligned  # (k, P, 7)
    pos = np.sqrt(np.mean(np.sum((demos[:, :, :3] - learned[None, :, :3]) ** 2, axis=2)))
    ang = quat.angle_deg(demos[:, :, 3:], np.broadcast_to(learned[None, :, 3:], demos[:, :, 3:].shape))
    return float(pos), float(np.sqrt(np.mean(ang ** 2)))


def learn_arm(arm: str, recordings: Sequence[Recording], stages: LearningStages, n_points: int,
              hook: Any = None, progress: Callable[[int, int], None] | None = None) -> tuple[ArmResult, dict[str, Any]]:
    """Low-level learning for one arm: distances, selection, alignment, GMM, GMR.

    Returns
    -------
    result : ArmResult
    metrics : dict
        ``rmse_position_m``, ``rmse_orientation_deg`` and the seconds each step took.
    """
    ids = tuple(i for i, r in enumerate(recordings) if arm in r.arms)
    streams = streams_for_arm(recordings, arm)
    poses = prepare_poses([s.pose for s in streams])
    times = [s.t - s.t[0] for s in streams]
    seconds: dict[str, float] = {}

    def timed(name: str, inputs: dict[str, Any], fn: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        start = time.perf_counter()
        out = run_stage(hook, name, {"arm": arm, **inputs}, fn)
        seconds[name] = time.perf_counter() - start
        return out

    distances = timed("distances", {"series": poses},
                      lambda: {"distances": stages.compute.pairwise(stages.dtw, poses, progress)})["distances"]
    selection = timed("select", {}, lambda: {
        "selection": stages.selector.select(poses, times, distances, stages.dtw), "recording_ids": ids,
    })["selection"]
    X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
    fitted = timed("gmm", {"X": X}, lambda: _fit(stages.gmm, X))
    model = fitted["model"]
    t_query = np.linspace(selection.t[0], selection.t[-1], n_points)
    trajectory = timed("gmr", {}, lambda: {"trajectory": gmr_maths.learned_trajectory(model, t_query)})["trajectory"]
    rmse_pos, rmse_deg = reproduction_error(selection, lambda t: gmr_maths.learned_trajectory(model, t).pose)
    result = ArmResult(arm=arm, recording_ids=ids, selection=selection, model=model,
                       trajectory=trajectory, log_likelihood=float(fitted["log_likelihood"]))
    return result, {"rmse_position_m": rmse_pos, "rmse_orientation_deg": rmse_deg, "seconds": seconds}


def _fit(gmm: GMM, X: np.ndarray) -> dict[str, Any]:
    gmm.fit(X)
    return {"model": gmm.model_, "log_likelihood": float(gmm.log_likelihood_)}


def learn(recordings: Sequence[Recording], stages: LearningStages, n_points: int = 400, hook: Any = None,
          progress: Callable[[int, int], None] | None = None) -> tuple[dict[str, ArmResult], dict[str, dict[str, Any]]]:
    """Low-level learning for every arm present in the recordings (left first).

    Returns
    -------
    results : dict of arm to ArmResult
    metrics : dict of arm to dict
    """
    check_recordings(recordings)
    present = {arm for r in recordings for arm in r.arms}
    arms = [a for a in ARMS if a in present] + sorted(present - set(ARMS))
    results, metrics = {}, {}
    for arm in arms:
        results[arm], metrics[arm] = learn_arm(arm, recordings, stages, n_points, hook, progress)
    return results, metrics


def trajectory_summary(result: ArmResult, metrics: dict[str, Any]) -> dict[str, Any]:
    """The ``summary.json`` entry of one arm (public names: keep them stable)."""
    sel = result.selection
    return {
        "similarity": sel.similarity.tolist(),
        "reference": int(result.recording_of(sel.reference)),
        "partner": int(result.recording_of(sel.partners[0])),
        "selected": [int(result.recording_of(i)) for i in sel.selected],
        "n_components": int(result.model.n_components),
        "log_likelihood": float(result.log_likelihood),
        "rmse_position_m": float(metrics["rmse_position_m"]),
        "rmse_orientation_deg": float(metrics["rmse_orientation_deg"]),
        "n_recordings": len(result.recording_ids),
        "seconds": {k: round(v, 4) for k, v in metrics.get("seconds", {}).items()},
    }


__all__ = ["LearningStages", "learn", "learn_arm", "prepare_poses", "reproduction_error", "run_stage",
           "trajectory_summary", "LearnedTrajectory"]
