"""``n_components="auto"``: 20 Gaussians for simple motions, 3 per stroke for periodic ones."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd.learning.components import AUTO_MIN, auto_components, motion_pieces, turns
from lfd.maths.gmr import learned_trajectory


def grating(strokes: int = 20, n: int = 2500, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Two aligned demonstrations of ``strokes`` back-and-forth strokes of 5 cm: X (2n, 8) and the mean (n, 3)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, float(strokes), n)
    rows, means = [], []
    for _ in range(2):
        xyz = np.column_stack([0.05 * np.sin(2 * np.pi * t), 0.01 * t, np.zeros(n)]) + rng.normal(0, 0.001, (n, 3))
        means.append(xyz)
        rows.append(np.column_stack([t, xyz, np.zeros((n, 3)), np.ones(n)]))
    return np.concatenate(rows), np.mean(means, axis=0)


def letter(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, 400)
    xyz = np.column_stack([np.sin(np.pi * t / 2), 0.3 * t, np.zeros_like(t)])
    demos = [np.column_stack([t, xyz + rng.normal(0, 0.001, xyz.shape), np.zeros((400, 3)), np.ones(400)])]
    return np.concatenate(demos * 2)


def test_a_simple_motion_keeps_twenty_components():
    assert motion_pieces(letter()) <= 3
    assert auto_components(letter())[0] == AUTO_MIN


def test_a_grating_of_twenty_strokes_gets_three_components_per_stroke_and_follows_them():
    X, mean = grating()
    k, pieces = auto_components(X)
    assert pieces == 41 and k == 123
    t = X[: len(mean), 0]
    errors = {}
    for n_components in (20, "auto"):
        gmm = lfd.create("gmm", "numpy", n_components=n_components, max_iter=60).fit(X)
        pose = learned_trajectory(gmm.model_, t).pose
        errors[n_components] = float(np.sqrt(np.mean(np.sum((pose[:, :3] - mean) ** 2, axis=1))))
    assert gmm.n_components_ == 123 and gmm.motion_pieces_ == 41
    assert errors["auto"] < 0.3 * errors[20], errors  # K = 20 smooths the strokes away


@pytest.mark.parametrize("name", ["numpy", "sklearn", "riemannian"])
def test_auto_is_the_default_of_both_backends(name):
    assert lfd.create("gmm", name).n_components == "auto"


def test_turns_count_reversals_taller_than_the_height_and_ignore_wobbles():
    assert turns(np.array([0.0, 1.0, 0.0, 1.0, 0.0]), 0.5) == 3
    assert turns(np.array([0.0, 1.0, 0.9, 1.0, 2.0]), 0.5) == 0  # a 0.1 wobble on the way up
    assert turns(np.array([0.0, -1.0, -0.2, -0.3, 0.5]), 0.5) == 1  # down, then up
    assert turns(np.zeros(10), 0.1) == 0
