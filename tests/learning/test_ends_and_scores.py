"""Pinned ends (no overshoot past the demonstrations' final pose) and the K scores of the GMM."""

from __future__ import annotations

import logging

import numpy as np

import lfd
from lfd.learning.ends import end_targets, final_point_error, pin_ends
from lfd.types import LearnedTrajectory


def test_pinning_puts_the_ends_on_the_demonstrations_and_leaves_the_middle(assembly, synth):
    recs = [synth.recording(seed=s) for s in (1, 2, 3)]
    result = synth.arm_results(recs, (0, 1), 100)["left"]
    sel, traj = result.selection, result.trajectory
    pose = traj.pose.copy()
    pose[-10:, 0] += np.linspace(0.0, 0.04, 10)  # a 4 cm overshoot at the end
    pose[:5, 2] -= 0.01
    shot = LearnedTrajectory(traj.t, pose, traj.covariance)
    assert final_point_error(shot, sel) > 0.03
    pinned = pin_ends(shot, sel)
    start, end = end_targets(sel)
    np.testing.assert_allclose(pinned.pose[[0, -1], :3], [start[:3], end[:3]], atol=1e-12)
    assert final_point_error(pinned, sel) < 1e-12
    m = len(pose)
    np.testing.assert_allclose(pinned.pose[m // 5 : -m // 5], shot.pose[m // 5 : -m // 5], atol=1e-12)
    steps = np.linalg.norm(np.diff(pinned.pose[:, :3], axis=0), axis=1)
    assert steps.max() < 2 * np.linalg.norm(np.diff(shot.pose[:, :3], axis=0), axis=1).max()  # no jump made
    np.testing.assert_allclose(np.linalg.norm(pinned.pose[:, 3:], axis=1), 1.0)


def test_the_gmm_reports_every_k_it_tried_and_warns_at_the_edge_of_its_range(data, caplog):
    X = data.clean_mixture(0)[0]  # three well-separated clusters
    gmm = lfd.create("gmm", "numpy", n_components="bic", n_components_range=[1, 2], random_state=0)
    with caplog.at_level(logging.WARNING, logger="lfd.gmm"):
        gmm.fit(X)
    assert gmm.n_components_ == 2 and sorted(gmm.n_components_scores_) == [1, 2]
    assert gmm.bic_ == gmm.n_components_scores_
    assert "chose K=2, the top of n_components_range [1, 2]" in caplog.text
    assert "gmm.n_components_range=[1, 4]" in caplog.text
    fixed = lfd.create("gmm", "numpy", n_components=3, random_state=0).fit(X)
    assert list(fixed.n_components_scores_) == [3] and fixed.bic_ is None


def test_a_k_inside_the_range_does_not_warn(data, caplog):
    X = data.clean_mixture(0)[0]
    gmm = lfd.create("gmm", "numpy", n_components="bic", n_components_range=[1, 6], random_state=0)
    with caplog.at_level(logging.WARNING, logger="lfd.gmm"):
        gmm.fit(X)
    assert gmm.n_components_ == 3 and "n_components_range" not in caplog.text
    assert len(gmm.n_components_scores_) == 6
