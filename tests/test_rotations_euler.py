"""z-x-z Euler angles read from R rebuild R, at gimbal lock too (θ = 0 and θ = π, where only
φ ± ψ is defined): the logged angles of a rigid body at rest orientation are usable."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotframes.rotations import R_from_euler_zxz, euler_zxz_from_R

EPS = np.finfo(np.float64).eps


def _rebuild_error(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    phi, theta, psi = euler_zxz_from_R(R)
    err = np.abs(R_from_euler_zxz(phi, theta, psi) - R).max(axis=(1, 2))
    return err, 16 * EPS * (1 + np.abs(phi) + np.abs(theta) + np.abs(psi))


def test_random_rotations_rebuild() -> None:
    R = Rotation.random(5000, random_state=3).as_matrix()
    err, tol = _rebuild_error(R)
    assert (err <= tol).all(), err.max()


@pytest.mark.parametrize("theta", [0.0, -0.0, np.pi, 1e-300, 1e-14, 1e-9, np.pi - 1e-12])
def test_gimbal_lock_rebuilds(theta: float) -> None:
    n = 50
    t = np.linspace(0, 2, n)
    R = R_from_euler_zxz(0.7 * t, np.full(n, theta), 1.3 - 0.4 * t)
    err, tol = _rebuild_error(R)
    assert (err <= tol).all(), err.max()


def test_identity_then_tilting_is_continuous() -> None:
    """A body that starts at R = I and tilts: φ at t = 0 is continued from the later
    samples (atan2 of a −0.0 gave φ = π at R = I), and R is rebuilt everywhere."""
    t = np.linspace(0, 1, 101)
    R = R_from_euler_zxz(np.full(101, 0.4), 0.5 * t, -0.4 + 2.0 * t)
    assert np.array_equal(R[0], np.eye(3)) or np.abs(R[0] - np.eye(3)).max() < 4 * EPS
    phi, theta, psi = euler_zxz_from_R(R)
    assert abs(phi[0] - 0.4) < 1e-9 and abs(psi[0] + 0.4) < 1e-9 and theta[0] == 0.0
    np.testing.assert_allclose(phi[1:], 0.4, atol=1e-12)
    np.testing.assert_allclose(psi[1:], -0.4 + 2.0 * t[1:], atol=1e-12)
    err = np.abs(R_from_euler_zxz(phi, theta, psi) - R).max()
    assert err < 16 * EPS * 4
