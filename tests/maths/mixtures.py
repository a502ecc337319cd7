"""Data for the GMM/GMR tests: synthetic mixtures and two real aligned pose demonstrations.

The builders are plain functions (seeded), exposed as the ``data`` fixture of tests/conftest.py.
"""

from __future__ import annotations

import numpy as np

from lfd.quaternion import make_continuous, to_hemisphere, wxyz_to_xyzw


def clean_mixture(seed: int, n_per: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three well-separated 3-D Gaussians: X (3 n_per, 3), and each cluster's sample means (3, 3)
    and biased sample covariances (3, 3, 3): what EM should find when the clusters do not overlap."""
    rng = np.random.default_rng(seed)
    means = np.array([[0.0, 0.0, 0.0], [10.0, 10.0, 0.0], [0.0, 12.0, 8.0]])
    parts = []
    for mu in means:
        a = rng.standard_normal((3, 3)) * 0.4
        cov = a @ a.T + 0.2 * np.eye(3)
        parts.append(rng.multivariate_normal(mu, cov, size=n_per))
    sample_means = np.stack([p.mean(axis=0) for p in parts])
    sample_covs = np.stack([np.cov(p, rowvar=False, bias=True) for p in parts])
    return np.vstack(parts), sample_means, sample_covs


def two_demos(seed: int, n: int = 1000, noise: float = 0.003) -> np.ndarray:
    """Two noisy copies of one smooth pose trajectory, stacked as [t, x, y, z, qx, qy, qz, qw], (2n, 8).

    The orientation is constant, so the four quaternion columns are degenerate (constant).
    """
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 10.0, n)
    pos = np.column_stack([0.3 * np.sin(t / 3), 0.2 * np.cos(t / 2), 0.1 * t / 10 + 0.5])
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    demos = [np.column_stack([t, pos + noise * rng.standard_normal(pos.shape), quat]) for _ in range(2)]
    return np.vstack(demos)


def real_pose_demos(path, n_demos: int = 2) -> np.ndarray:
    """The first demonstrations of a RoboTasks9 task as (n_demos * 1000, 8) in lfd's convention.

    The file holds (9, 1000, 7) with positions in centimetres and scalar-first
    quaternions; we convert at the border: metres, scalar-last, one hemisphere.
    """
    raw = np.load(path, allow_pickle=False)[:n_demos]
    t = np.arange(raw.shape[1]) / 60.0  # the upstream loaders' 60 Hz clock
    rows = []
    ref = None
    for demo in raw:
        q = make_continuous(wxyz_to_xyzw(demo[:, 3:]))
        ref = q[0] if ref is None else ref
        rows.append(np.column_stack([t, demo[:, :3] / 100.0, to_hemisphere(q, ref)]))
    return np.vstack(rows)
