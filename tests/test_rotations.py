"""rotframes.rotations against closed forms written out here."""

from __future__ import annotations

import numpy as np

from rotframes.rotations import (
    Q_from_quat,
    R_from_euler_zxz,
    R_from_rotvec,
    Rx,
    Rz,
    euler_zxz_from_R,
    quat_from_euler_zxz,
    quat_from_R,
)

ANGLES = np.linspace(-3.0, 3.0, 13)


def test_elementary_rotations_turn_the_axes() -> None:
    a = ANGLES
    x = np.einsum("nij,j->ni", Rz(a), [1.0, 0.0, 0.0])
    np.testing.assert_allclose(x, np.stack([np.cos(a), np.sin(a), 0 * a], axis=1), atol=1e-15)
    y = np.einsum("nij,j->ni", Rx(a), [0.0, 1.0, 0.0])
    np.testing.assert_allclose(y, np.stack([0 * a, np.cos(a), np.sin(a)], axis=1), atol=1e-15)


def test_euler_zxz_round_trip_and_third_row() -> None:
    phi, theta, psi = 0.3 + 0.1 * ANGLES, 0.2 + 0.05 * (ANGLES + 3), 0.5 - 0.1 * ANGLES
    R = R_from_euler_zxz(phi, theta, psi)
    # (H.3.12): the third row of R is (sθ sφ, −sθ cφ, cθ)
    np.testing.assert_allclose(R[:, 2], np.stack([np.sin(theta) * np.sin(phi),
                                                  -np.sin(theta) * np.cos(phi),
                                                  np.cos(theta)], axis=1), atol=1e-15)
    back = euler_zxz_from_R(R)
    for got, want in zip(back, (phi, theta, psi), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-14)


def test_quaternions_agree_with_the_matrices() -> None:
    q = quat_from_euler_zxz(0.4, 1.1, -0.7)
    Q = Q_from_quat(q[None])[0]
    np.testing.assert_allclose(Q, R_from_euler_zxz([0.4], [1.1], [-0.7])[0].T, atol=1e-15)
    xyzw = quat_from_R(Q[None])[0]
    assert xyzw[3] >= 0
    np.testing.assert_allclose(np.abs(xyzw), np.abs(np.r_[q[1:], q[0]]), atol=1e-15)


def test_rotation_vector_about_z_is_Rz() -> None:
    v = np.outer(ANGLES, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(R_from_rotvec(v), Rz(ANGLES), atol=1e-15)


def _scipy_quat(M: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(M).as_quat()
    return q * np.where(q[:, 3:] < 0, -1.0, 1.0)


def test_quat_from_R_is_scipys_to_the_bit() -> None:
    """The vectorised path gives scipy's bits: random rotations, every case of its choice (the
    trace and each diagonal entry largest, half turns, ties), and matrices scipy
    orthogonalises first (off by 1e-9: scipy's own path) or not (off by 3e-13)."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(29)
    angles = np.linspace(-np.pi, np.pi, 721)
    M = np.concatenate([Rotation.random(3000, rng=rng).as_matrix(),
                        *(R_from_rotvec(np.outer(angles, axis)) for axis in np.eye(3)),
                        np.array([np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]),
                                  np.diag([-1.0, -1, 1])])])
    for noise in (0.0, 3e-13, 1e-9):
        X = M + rng.normal(0.0, noise, M.shape) if noise else M
        got, want = quat_from_R(X), _scipy_quat(X)
        assert got.view(np.uint64).tolist() == want.view(np.uint64).tolist(), noise


def test_quat_from_R_refuses_a_reflection_as_scipy_does() -> None:
    import pytest

    M = np.array([np.eye(3), np.diag([1.0, 1.0, -1.0])])
    with pytest.raises(ValueError, match="determinant"):
        quat_from_R(M)
