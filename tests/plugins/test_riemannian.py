"""gmm=riemannian: EM and GMR on R^4 x S^3 (lfd/maths/manifold.py, plugins/lfd_riemannian)."""

from __future__ import annotations

import numpy as np
import pytest

import lfd
from lfd import quaternion as quat
from lfd.errors import DataError
from lfd.maths.gmr import learned_trajectory
from lfd.maths.manifold import ManifoldMixture, exp_map, log_map, quat_exp, quat_log
from tests.app.test_cli import FAST, lfd_cli, summary_of
from tests.conftest import shared_data


def turning(total_deg: float = 200.0, n: int = 300, seed: int = 0, flip_signs: bool = True) -> tuple[np.ndarray, ...]:
    """Two demonstrations turning ``total_deg`` about z while moving along x: X (2n, 8), t (n,), true angle (n,)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 3.0, n)
    angle = np.radians(total_deg) * (3 * (t / 3) ** 2 - 2 * (t / 3) ** 3)
    rows = []
    for _ in range(2):
        noisy = angle + rng.normal(0.0, np.radians(0.5), n)
        q = quat.from_axis_angle([0.0, 0.0, 1.0], noisy)
        if flip_signs:  # q -> -q on random samples: the same rotations
            q[rng.random(n) < 0.5] *= -1.0
        xyz = np.column_stack([0.1 * t, np.zeros(n), np.zeros(n)]) + rng.normal(0, 1e-3, (n, 3))
        rows.append(np.column_stack([t, xyz, q]))
    return np.concatenate(rows), t, np.degrees(angle)


def test_log_and_exp_are_inverse_and_sign_free():
    rng = np.random.default_rng(1)
    q = quat.normalize(rng.normal(size=(50, 4)))
    np.testing.assert_allclose(np.abs(np.sum(quat_exp(quat_log(q)) * q, axis=1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_log(q), quat_log(-q), atol=1e-12)
    # the rotation vector's length is the rotation angle, at most 180 degrees
    np.testing.assert_allclose(np.degrees(np.linalg.norm(quat_log(q), axis=1)), quat.angle_deg(q, [0, 0, 0, 1]))
    base = np.concatenate([rng.normal(size=4), q[0]])
    points = np.column_stack([rng.normal(size=(50, 4)), q])
    back = exp_map(base, log_map(base, points))
    np.testing.assert_allclose(back[:, :4], points[:, :4], atol=1e-12)
    np.testing.assert_allclose(quat.angle_deg(back[:, 4:], q), 0.0, atol=1e-5)


def test_a_turn_through_more_than_180_degrees_with_flipped_signs_is_learned():
    X, t, truth = turning()
    gmm = lfd.create("gmm", "riemannian", n_components=8).fit(X)
    assert isinstance(gmm.model_, ManifoldMixture)
    np.testing.assert_allclose(np.linalg.norm(gmm.model_.means[:, 4:], axis=1), 1.0, atol=1e-12)
    out = learned_trajectory(gmm.model_, t)
    target = quat.from_axis_angle([0.0, 0.0, 1.0], np.radians(truth))
    error = quat.angle_deg(out.pose[:, 3:], target)
    assert error.max() < 2.0, error.max()
    # the covariance keeps the Euclidean backends' layout: (m, 7, 7), symmetric, no variance off the sphere
    assert out.covariance.shape == (len(t), 7, 7)
    np.testing.assert_allclose(
        np.einsum("mi,mij,mj->m", out.pose[:, 3:], out.covariance[:, 3:, 3:], out.pose[:, 3:]), 0, atol=1e-12
    )
    # Euclidean EM on the same components, whose signs were never made continuous, averages q with -q
    euclid = lfd.create("gmm", "numpy", n_components=8).fit(X)
    with np.errstate(all="ignore"):
        try:
            flat = quat.angle_deg(learned_trajectory(euclid.model_, t).pose[:, 3:], target).max()
        except DataError:
            flat = 180.0
    assert flat > 10.0 * error.max()


def test_it_agrees_with_the_euclidean_backend_where_orientations_are_close():
    X, t, _truth = turning(total_deg=30.0, flip_signs=False)
    a = learned_trajectory(lfd.create("gmm", "riemannian", n_components=6).fit(X).model_, t)
    b = learned_trajectory(lfd.create("gmm", "numpy", n_components=6).fit(X).model_, t)
    assert quat.angle_deg(a.pose[:, 3:], b.pose[:, 3:]).max() < 0.5
    assert np.abs(a.pose[:, :3] - b.pose[:, :3]).max() < 2e-3


def test_samples_that_are_not_poses_say_what_to_fit():
    with pytest.raises(DataError, match=r"RiemannianGMM.fit needs samples \[t, x, y, z, qx, qy, qz, qw\].*received 3"):
        lfd.create("gmm", "riemannian", n_components=2).fit(np.zeros((20, 3)))
    X, _, _ = turning()
    X[5, 4:] = 0.0
    with pytest.raises(DataError, match=r"unit quaternions in columns 4-7: received a quaternion of norm 0 at row 5"):
        lfd.create("gmm", "riemannian", n_components=2).fit(X)


@pytest.mark.slow
def test_gmm_riemannian_from_the_cli_on_real_7d_recordings(tmp_path):
    data = shared_data("baxter_valve", "BaxterValveDemos2.mat")
    run_dir = tmp_path / "run"
    lfd_cli(
        ["stage=learn", "source=files", f"source.path={data}", "gmm=riemannian", f"hydra.run.dir={run_dir}", *FAST],
        tmp_path,
        tmp_path / "home",
    )
    left = summary_of(run_dir)["arms"]["left"]
    assert left["n_components"] == 20
    assert left["rmse_position_m"] < 0.05 and left["rmse_orientation_deg"] < 10
    assert left["final_point_error_m"] < 1e-9
