"""``selector.k=auto`` keeps the demonstrations that agree with the reference; the common path keeps every sample."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError
from lfd.learning.poses import prepare_poses
from lfd.types import ArmStream, Recording
from lfd_paper.selector import agreeing, align_on_path, star_path


def demos(n_good: int = 6, detour_m: float = 0.15, seed: int = 0) -> list[np.ndarray]:
    """``n_good`` similar reaches (a few mm apart) and one with a detour of ``detour_m`` over its middle fifth."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n_good + 1):
        n = int(rng.integers(80, 120))
        u = np.linspace(0.0, 1.0, n)
        xyz = np.column_stack([0.5 * u, 0.2 * np.sin(np.pi * u), 0.1 * u]) + rng.normal(0, 0.003, 3)
        if i == n_good:
            xyz[:, 2] += detour_m * np.exp(-(((u - 0.5) / 0.1) ** 2))
        out.append(np.column_stack([xyz, np.zeros((n, 3)), np.ones(n)]))
    return out


def selected(poses: list[np.ndarray], k: int | str):
    times = [np.arange(len(p)) * 0.01 for p in poses]
    dtw = lfd.create("dtw", "numba")
    prepared = prepare_poses(poses, report=False)
    return lfd.create("selector", "paper", k=k).select(prepared, times, dtw.pairwise(prepared), dtw)


def test_auto_leaves_out_the_detour_and_keeps_every_demonstration_that_agrees():
    sel = selected(demos(), "auto")
    assert sorted(sel.selected) == [0, 1, 2, 3, 4, 5]
    assert sel.aligned.shape[0] == 6


def test_auto_keeps_at_least_the_pair():
    # two demonstrations: the partner is kept however far it is
    assert len(selected(demos(n_good=1, detour_m=0.3), "auto").selected) == 2
    d = np.array([np.inf, 1.0, 10.0, 11.0, 12.0])  # the nearest is an outlier among the distances: kept anyway
    assert agreeing(d)[0] == 1


def test_agreeing_is_a_robust_limit_on_the_distances_to_the_reference():
    d = np.array([1.0, 1.1, np.inf, 0.9, 1.05, 3.0])
    assert agreeing(d) == [3, 0, 4, 1]  # nearest first; 3.0 is beyond median + 3 robust deviations
    # close agreement (a tiny MAD) does not cut a demonstration within a quarter of the median's spread
    assert agreeing(np.array([np.inf, 1.0, 1.0, 1.0, 1.5])) == [1, 2, 3, 4]


def test_k_2_is_the_papers_pair():
    poses = demos()
    sel = selected(poses, 2)
    dtw = lfd.create("dtw", "numba")
    prepared = prepare_poses(poses, report=False)
    a, b = prepared[sel.reference], prepared[sel.partners[0]]
    path = dtw.path(a, b)
    times = [np.arange(len(p)) * 0.01 for p in poses]
    aligned, t = align_on_path(a, b, path, times[sel.reference], times[sel.partners[0]])
    np.testing.assert_array_equal(sel.path, path)
    np.testing.assert_array_equal(sel.aligned, aligned)
    np.testing.assert_array_equal(sel.t, t)


def test_the_common_path_keeps_every_sample_of_every_partner_in_unit_steps():
    paths = [
        np.array([[0, 0], [1, 1], [1, 2], [1, 3], [2, 4]]),  # three samples matched to reference sample 1
        np.array([[0, 0], [0, 1], [1, 2], [2, 2]]),
    ]
    common = star_path(paths)
    np.testing.assert_array_equal(common, [[0, 0, 0], [0, 0, 1], [1, 1, 2], [1, 2, 2], [1, 3, 2], [2, 4, 2]])
    np.testing.assert_array_equal(star_path(paths[:1])[:, 1], paths[0][:, 1])  # one partner: its own path


def test_no_aligned_demonstration_moves_faster_than_it_did():
    """Before the common path, a further partner's samples matched to one reference sample were averaged into one
    point: its aligned series jumped (half a stretch at once) and the common clock had a gap where GMR had no data."""
    sel = selected(demos(), "all")
    own = max(np.linalg.norm(np.diff(p[:, :3], axis=0), axis=1).max() for p in demos())
    steps = np.linalg.norm(np.diff(sel.aligned[:, :, :3], axis=1), axis=2)
    assert steps.max() <= own + 1e-12
    assert sel.t[0] == 0.0 and np.diff(sel.t).max() <= 0.01 + 1e-6  # no gap: at most one sample period


def test_auto_is_accepted_and_other_words_are_refused():
    assert lfd.create("selector", "paper", k="auto").k == "auto"
    with pytest.raises(ParameterError, match=r"The 'k' parameter of PaperSelector must be .*'auto'"):
        lfd.create("selector", "paper", k="most")


def test_auto_runs_in_learn_arm():
    from lfd.learning.arms import LearningStages, learn_arm

    recs = [
        Recording(arms={"left": ArmStream(t=np.arange(len(p)) * 0.01, pose=p, gripper=np.zeros(len(p), bool))})
        for p in demos()
    ]
    stages = LearningStages(
        lfd.create("dtw", "numba"),
        lfd.create("compute", "local"),
        lfd.create("selector", "paper", k="auto"),
        lfd.create("gmm", "numpy", random_state=0),
    )
    result = learn_arm("left", recs, stages, 200)
    assert 6 not in result.selection.selected and len(result.selection.selected) == 6
