"""The low-level learning of every arm (paper section 3.1): distances, selection and alignment, GMM, GMR.

:func:`learn_arms` is what ``python -m lfd stage=learn`` runs for the recordings, and what a library
user, a notebook (:func:`lfd.learn`) or a plugin calls::

    from lfd.learning.arms import LearningStages, learn_arms

    stages = LearningStages(lfd.create("dtw", "numba"), lfd.create("compute", "local"),
                            lfd.create("selector", "paper"), lfd.create("gmm", "numpy"))
    results = learn_arms(recordings, stages)          # arm -> ArmResult

Each part runs as a step (:func:`lfd.steps.step`, labelled with its arm), so that observers given as
``hook`` (a pluggy hook relay) see its inputs and outputs; without one, nothing is announced.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lfd import checks
from lfd.learning.ends import pin_ends
from lfd.learning.frames import Framed, selection_frames
from lfd.learning.poses import prepare_poses, reproduction_error
from lfd.maths.gmr import TIME_SD_FLOOR, learned_trajectory
from lfd.params import Interval, check_param
from lfd.stages import GMM, FramedGMM
from lfd.steps import LearningStages, Progress, progress_of, step
from lfd.types import ARMS, ArmResult, Distances, Fitted, Learned, Recording, Reproduced, Selected, Selection

__all__ = [
    "N_POINTS",
    "LearningStages",
    "learn_arms",
    "learn_arm",
    "pairwise_distances",
    "select",
    "fit_mixture",
    "regress",
]

#: samples of the learned trajectory: at least 2; at most 100,000 (39 MB of covariances per arm)
N_POINTS = [Interval(int, 2, 100_000)]


def learn_arms(
    recordings: Sequence[Recording], stages: LearningStages, n_points: int = 400, hook: Any = None
) -> dict[str, ArmResult]:
    """Low-level learning of every arm present in the recordings (left first), as step ``learn``.

    Parameters
    ----------
    recordings : sequence of Recording
        At least two with each arm learned.
    stages : LearningStages
        The configured DTW, compute, selector and GMM stage objects.
    n_points : int
        Samples of each learned trajectory (2 .. 100,000).
    hook : pluggy hook relay, optional
        The observers' (``pm.hook``); None announces nothing.

    Returns
    -------
    dict of str to ArmResult
        Per arm its selection, model, learned trajectory (n_points, 7) and errors.
    """
    return step(hook, "learn", _learn_arms, recordings=recordings, stages=stages, n_points=n_points, hook=hook).results


def _learn_arms(recordings: Sequence[Recording], stages: LearningStages, n_points: int, hook: Any) -> Learned:
    check_param("learn_arms", "n_points", n_points, N_POINTS)
    checks.require_recordings(recordings, "learn_arms")
    checks.check_recordings(recordings)
    present = {arm for r in recordings for arm in r.arms}
    arms = [a for a in ARMS if a in present] + sorted(present - set(ARMS))
    return Learned({arm: learn_arm(arm, recordings, stages, n_points, hook) for arm in arms})


def learn_arm(
    arm: str, recordings: Sequence[Recording], stages: LearningStages, n_points: int, hook: Any = None
) -> ArmResult:
    """Low-level learning for one arm: distances, selection and alignment, GMM, GMR (see :func:`learn_arms`)."""
    ids = tuple(i for i, r in enumerate(recordings) if arm in r.arms)
    streams = checks.streams_for_arm(recordings, arm)
    poses = prepare_poses([s.pose for s in streams], f"arm {arm!r}")
    times = [s.t - s.t[0] for s in streams]
    label = {"arm": arm}
    progress = progress_of(hook, f"dtw {arm}")
    distances = step(
        hook, "distances", pairwise_distances, labels=label, series=poses, stages=stages, progress=progress
    ).distances
    selection = step(
        hook,
        "select",
        select,
        labels=label,
        series=poses,
        times=times,
        distances=distances,
        stages=stages,
        recording_ids=ids,
    ).selection
    X = np.concatenate([np.column_stack([selection.t, demo]) for demo in selection.aligned])
    # gmm=tpgmm sees each selected demonstration from its frames (its start, the world, its grasps' objects)
    frames = selection_frames(recordings, arm, ids, selection) if isinstance(stages.gmm, FramedGMM) else None
    progress_em = progress_of(hook, f"EM {arm}")
    fitted = step(hook, "gmm", fit_mixture, labels=label, X=X, gmm=stages.gmm, progress=progress_em, frames=frames)
    out = step(hook, "gmr", regress, labels=label, model=fitted.model, selection=selection, n_points=n_points)
    return ArmResult(
        arm,
        ids,
        selection,
        fitted.model,
        out.trajectory,
        fitted.log_likelihood,
        out.rmse_position_m,
        out.rmse_orientation_deg,
        fitted.scores,
    )


# --------------------------------------------------------------------------- the steps of one arm
def pairwise_distances(series: list[np.ndarray], stages: LearningStages, progress: Progress) -> Distances:
    """Per-dimension DTW distances (N, N, 7) between the prepared pose series (N of shape (n_i, 7))."""
    distances = stages.compute.pairwise(stages.dtw, series, progress)
    owner = f"DTW backend {type(stages.dtw).__name__} (through {type(stages.compute).__name__})"
    return Distances(checks.check_distances(distances, len(series), owner))


def select(
    series: list[np.ndarray],
    times: list[np.ndarray],
    distances: np.ndarray,
    stages: LearningStages,
    recording_ids: tuple[int, ...],
) -> Selected:
    """Paper eq. 1-2: the reference and its partner(s), aligned by DTW (``distances`` (N, N, 7))."""
    return Selected(stages.selector.select(series, times, distances, stages.dtw), recording_ids)


def fit_mixture(X: np.ndarray, gmm: GMM, progress: Progress = None, frames: Framed | None = None) -> Fitted:
    """EM on ``X`` (n_samples, 8) = [t, pose]; ``scores``: K -> BIC of every K the backend tried.

    ``frames`` (:func:`lfd.learning.frames.selection_frames`: rows per demonstration, their frames (N, F, 7),
    the frames' names) go to a :class:`~lfd.stages.FramedGMM`'s ``fit_frames`` (``gmm=tpgmm``).
    """
    if frames is not None and isinstance(gmm, FramedGMM):
        gmm.fit_frames(X, *frames)
    else:
        gmm.fit(X, progress=progress)
    assert gmm.log_likelihood_ is not None, f"{type(gmm).__name__}.fit did not set log_likelihood_"
    scores = gmm.n_components_scores_ or {}
    return Fitted(gmm.model_, float(gmm.log_likelihood_), {int(k): float(v) for k, v in scores.items()})


def regress(model: Any, selection: Selection, n_points: int) -> Reproduced:
    """Paper eq. 4 on ``n_points`` times, with the ends pinned to the demonstrations' (:mod:`lfd.learning.ends`)."""

    # the paper's pair (k=2) as fitted (eq. 4); the floor against jumps is for more demonstrations, where EM fits
    # components far narrower than their spacing (on the pair it only blurs: right arm RMSE 5.8 -> 8.8 mm)
    floor = TIME_SD_FLOOR if len(selection.aligned) > 2 else 0.0

    def at(t: np.ndarray) -> Any:
        return pin_ends(learned_trajectory(model, t, floor), selection)

    rmse_pos, rmse_deg = reproduction_error(selection, lambda t: at(t).pose)
    return Reproduced(at(np.linspace(selection.t[0], selection.t[-1], n_points)), rmse_pos, rmse_deg)
