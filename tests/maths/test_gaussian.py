"""Gaussian maths of the GMM backends (lfd/maths/gaussian.py): sliced initialisations, BIC parameter count."""

from __future__ import annotations

import numpy as np

from lfd.maths.gaussian import motion_sliced_init, n_parameters, time_sliced_init


def test_motion_slices_spend_few_components_on_a_wait():
    # two aligned demos: 10 s of motion along x, then 10 s holding still
    t = np.linspace(0.0, 20.0, 401)
    x = np.minimum(t, 10.0) / 10.0
    X = np.vstack([np.column_stack([t, x + dx, np.zeros_like(t)]) for dx in (0.0, 0.01)])
    n_waiting = {
        name: int((init(X, 8, 1e-6).means[:, 0] > 10.0).sum())
        for name, init in (("time", time_sliced_init), ("motion", motion_sliced_init))
    }
    assert n_waiting == {"time": 4, "motion": 2}  # half the progress is time: a quarter of it is the wait
    np.testing.assert_array_equal(
        motion_sliced_init(X[:, :1], 3, 1e-6).means, time_sliced_init(X[:, :1], 3, 1e-6).means
    )


def test_bic_parameter_count_for_full_covariances():
    # K=1, D=2: 2 means + 3 covariance entries; each extra component adds a prior, 2 means, 3 entries
    assert n_parameters(1, 2) == 5
    assert n_parameters(3, 2) == 2 + 3 * 2 + 3 * 3
    assert n_parameters(4, 8) == 3 + 32 + 4 * 36
