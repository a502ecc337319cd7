import numpy as np

from lfd import quaternion as quat


def test_make_continuous_removes_sign_flips():
    rng = np.random.default_rng(0)
    axis = np.array([0.0, 0.0, 1.0])
    q = quat.from_axis_angle(axis, np.linspace(0, 1.0, 50))
    flipped = q * np.where(rng.random(50) < 0.5, -1.0, 1.0)[:, None]
    fixed = quat.make_continuous(flipped)
    assert np.all(np.einsum("ij,ij->i", fixed[1:], fixed[:-1]) > 0)
    assert np.allclose(np.abs(np.sum(fixed * q, axis=1)), 1.0)


def test_angle_ignores_sign():
    q = quat.from_axis_angle([1.0, 0, 0], 0.3)
    assert np.isclose(quat.angle_deg(q, -q), 0.0, atol=1e-6)
    assert np.isclose(quat.angle_deg(q, quat.from_axis_angle([1.0, 0, 0], 0.5)), np.degrees(0.2))


def test_rotate_and_multiply_agree():
    a = quat.from_axis_angle([0, 0, 1.0], np.pi / 2)
    v = np.array([1.0, 0, 0])
    assert np.allclose(quat.rotate(a, v), [0, 1, 0])
    both = quat.multiply(a, a)
    assert np.allclose(quat.rotate(both, v), [-1, 0, 0])
    assert np.allclose(quat.multiply(a, quat.conjugate(a)), [0, 0, 0, 1])


def test_wxyz_conversion():
    assert np.allclose(quat.wxyz_to_xyzw(np.array([1.0, 0, 0, 0])), [0, 0, 0, 1])


def test_from_matrix_matches_scipy_including_half_turns():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    rotations = list(Rotation.random(200, random_state=4))
    rotations += [Rotation.from_rotvec(np.pi * a / np.linalg.norm(a)) for a in rng.normal(size=(20, 3))]
    rotations += [Rotation.from_rotvec(np.pi * np.eye(3)[i]) for i in range(3)] + [Rotation.identity()]
    for r in rotations:
        q = quat.from_matrix(r.as_matrix())
        assert np.isclose(np.linalg.norm(q), 1.0) and q[3] >= 0
        expected = r.as_quat()
        np.testing.assert_allclose(q, expected if expected[3] >= 0 else -expected, atol=1e-12)
