"""No jumps: a component far narrower in time than the others' spacing cannot take GMR's output over between samples."""

from __future__ import annotations

import numpy as np
import pytest

from lfd import quaternion as quat
from lfd.learning.poses import max_steps
from lfd.maths.gmr import TIME_SD_FLOOR, learned_trajectory, time_floored
from lfd.maths.manifold import ManifoldMixture
from lfd.types import MixtureModel


def narrow_in_the_middle() -> MixtureModel:
    """Eleven components along a slow reach turning 20 degrees, and one 1 ms wide at t = 0.52 s, 20 cm and 90 degrees
    off: what EM fits to a stretch that one of many aligned demonstrations makes while the common clock barely moves."""
    k = 11
    t = np.linspace(0.0, 1.0, k)
    q = quat.from_axis_angle([0.0, 0.0, 1.0], np.radians(20.0 * t))
    means = np.column_stack([t, 0.3 * t, np.zeros(k), np.zeros(k), q])
    covs = np.tile(np.diag([0.06**2, 4e-4, 1e-4, 1e-4, *(1e-4,) * 4]), (k, 1, 1))
    covs[:, 0, 1] = covs[:, 1, 0] = 0.3 * 0.06**2  # each follows the reach's slope
    odd_q = quat.from_axis_angle([1.0, 0.0, 0.0], np.radians(90.0))
    odd = np.concatenate([[0.52, 0.156, 0.2, 0.0], odd_q])
    odd_cov = np.diag([0.001**2, *(1e-6,) * 7])
    priors = np.append(np.full(k, 0.99 / k), 0.01)
    return MixtureModel(priors, np.vstack([means, odd]), np.concatenate([covs, odd_cov[None]]))


def test_a_narrow_component_no_longer_turns_the_output_between_two_samples():
    model = narrow_in_the_middle()
    t = np.linspace(0.0, 1.0, 400)
    from lfd.maths.gmr import gmr

    raw, _ = gmr(model, t)  # without the floor: the narrow component takes over for a few samples
    raw_q = raw[:, 3:] / np.linalg.norm(raw[:, 3:], axis=1, keepdims=True)
    assert quat.angle_deg(raw_q[1:], raw_q[:-1]).max() > 20.0
    step_m, turn_deg = max_steps(learned_trajectory(model, t).pose)
    assert turn_deg < 1.0  # the reach turns 0.05 degrees per sample
    assert step_m < 0.002  # and moves 0.75 mm per sample


def test_the_floor_raises_only_the_narrow_variances():
    model = narrow_in_the_middle()
    floored = time_floored(model)
    spacing = np.ptp(model.means[:, 0]) / (len(model.means) - 1)
    np.testing.assert_allclose(floored.covariances[-1, 0, 0], (TIME_SD_FLOOR * spacing) ** 2)
    # the others, 60 ms wide, are above the floor (26 ms)
    np.testing.assert_array_equal(floored.covariances[:-1], model.covariances[:-1])
    np.testing.assert_array_equal(floored.means, model.means)
    assert np.all(np.linalg.eigvalsh(floored.covariances) > 0)
    assert time_floored(model, share=0.0) is model


def test_a_manifold_mixture_is_floored_in_its_tangent_covariances_too():
    model = narrow_in_the_middle()
    tangent = np.tile(np.diag([0.001**2, *(1e-4,) * 6]), (len(model.means), 1, 1))
    manifold = ManifoldMixture.from_tangent(model.priors, model.means, tangent)
    floored = time_floored(manifold)
    assert isinstance(floored, ManifoldMixture)
    assert floored.tangent_covariances[0, 0, 0] == pytest.approx(floored.covariances[0, 0, 0])
    assert floored.tangent_covariances[0, 0, 0] > tangent[0, 0, 0]
