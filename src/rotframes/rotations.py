"""Rotation matrices, z-x-z Euler angles and quaternions: every conversion, once.

Names read ``<to>_from_<from>``.  ``R`` maps S to S' components, its rows the e'_n (1.1.2);
``Q = Rᵀ`` maps body (S') to S components.  Euler angles are Goldstein's z-x-z (φ, θ, ψ),
``Q = Rz(φ) Rx(θ) Rz(ψ)`` (H.3.1).  Quaternions are scalar first (w, x, y, z), except the
Foxglove (x, y, z, w) of :func:`quat_from_R`.  Closed forms stay numpy: their rounding is logged.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.kinematics import Array

__all__ = [
    "Q_entries",
    "Q_from_quat",
    "R_from_euler_zxz",
    "R_from_rotvec",
    "Rx",
    "Rz",
    "euler_zxz_from_R",
    "quat_from_R",
    "quat_from_euler_zxz",
    "quat_mul",
]


# -- elementary rotations ------------------------------------------------------------------
def Rz(phi: Array) -> Array:
    """Build the active rotation matrices Rz(φ) about e_3 (A.1).

    Parameters
    ----------
    phi : (N,) float64
        Angles, rad (any shape).

    Returns
    -------
    (N, 3, 3) float64
        Rz(φ) for each angle.
    """
    c, s = np.cos(phi), np.sin(phi)
    out = np.zeros(np.shape(phi) + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def Rx(theta: Array) -> Array:
    """Build the active rotation matrices Rx(θ) about e_1 (A.1).

    Parameters
    ----------
    theta : (N,) float64
        Angles, rad (any shape).

    Returns
    -------
    (N, 3, 3) float64
        Rx(θ) for each angle.
    """
    c, s = np.cos(theta), np.sin(theta)
    out = np.zeros(np.shape(theta) + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1] = c
    out[..., 1, 2] = -s
    out[..., 2, 1] = s
    out[..., 2, 2] = c
    return out


# -- z-x-z Euler angles --------------------------------------------------------------------
def R_from_euler_zxz(phi: Array, theta: Array, psi: Array) -> Array:
    """Build ``R = Rz(−ψ) Rx(−θ) Rz(−φ)`` from z-x-z Euler angles (H.3.9).

    Parameters
    ----------
    phi, theta, psi : (N,) float64
        Euler angles φ, θ, ψ, rad.

    Returns
    -------
    (N, 3, 3) float64
        R, S components -> S' components; its rows are the e'_n (H.3.12).
    """
    return np.einsum("nij,njk,nkl->nil", Rz(-np.asarray(psi)), Rx(-np.asarray(theta)),
                     Rz(-np.asarray(phi)))


def euler_zxz_from_R(R: Array) -> tuple[Array, Array, Array]:
    """Compute the z-x-z Euler angles of attitudes R (H.3.12).

    From the third row ``(sθ sφ, −sθ cφ, cθ)`` and third column ``(sψ sθ, cψ sθ, cθ)``.

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitudes, S components -> S' components, in time order.

    Returns
    -------
    phi, theta, psi : (N,) float64
        φ, θ, ψ, rad; θ in [0, π], φ and ψ unwrapped in time.
    """
    theta = np.arctan2(np.hypot(R[:, 2, 0], R[:, 2, 1]), R[:, 2, 2])
    phi = np.unwrap(np.arctan2(R[:, 2, 0], -R[:, 2, 1]))
    psi = np.unwrap(np.arctan2(R[:, 0, 2], R[:, 1, 2]))
    return phi, theta, psi


# -- quaternions ---------------------------------------------------------------------------
# Q_entries is written with component arithmetic only, so that one function serves both the
# scalar right-hand side inside solve_ivp (Python floats: fast) and the vectorised output.
def Q_entries(w: Any, x: Any, y: Any, z: Any) -> tuple[tuple[Any, Any, Any], ...]:
    """Compute the entries of Q (body -> S) of a unit quaternion, row by row.

    Parameters
    ----------
    w, x, y, z : float or (N,) float64
        The quaternion's components, scalar first.

    Returns
    -------
    tuple of 3 tuples of 3 float or (N,) float64
        ``Q[i][j]``, of the inputs' type and shape.
    """
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def Q_from_quat(q: Array) -> Array:
    """Build the rotation matrices Q (body -> S, columns e'_n) of unit quaternions.

    Parameters
    ----------
    q : (N, 4) float64
        Unit quaternions (w, x, y, z).

    Returns
    -------
    (N, 3, 3) float64
        Q for each quaternion.
    """
    return np.stack([np.stack(row, axis=-1) for row in Q_entries(*q.T)], axis=-2)


def quat_mul(a: Array, b: Array) -> Array:
    """Multiply quaternions: ``a ⊗ b``.

    Parameters
    ----------
    a, b : (..., 4) float64
        Quaternions (w, x, y, z), broadcastable.

    Returns
    -------
    (..., 4) float64
        The products (w, x, y, z).
    """
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_from_euler_zxz(phi: float, theta: float, psi: float) -> Array:
    """Compute the unit quaternion of ``Q = Rz(φ) Rx(θ) Rz(ψ)`` (H.3.1).

    Parameters
    ----------
    phi, theta, psi : float
        z-x-z Euler angles, rad.

    Returns
    -------
    (4,) float64
        The quaternion (w, x, y, z).
    """
    qz1 = np.array([math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)])
    qx = np.array([math.cos(theta / 2), math.sin(theta / 2), 0.0, 0.0])
    qz2 = np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])
    return quat_mul(quat_mul(qz1, qx), qz2)


def quat_from_R(M: Array) -> Array:
    """Compute the unit quaternions of the rotations M applies (scipy's ``from_matrix``).

    Parameters
    ----------
    M : (N, 3, 3) float64
        Rotation matrices.

    Returns
    -------
    (N, 4) float64
        Quaternions (x, y, z, w), Foxglove's order, with w >= 0.
    """
    q = Rotation.from_matrix(np.asarray(M, dtype=np.float64)).as_quat()
    return q * np.where(q[:, 3:] < 0, -1.0, 1.0)


def R_from_rotvec(rotvec: Array) -> Array:
    """Build ``exp([θ n]×)`` from rotation vectors θ n (Rodrigues; scipy).

    Parameters
    ----------
    rotvec : (N, 3) float64
        Rotation vectors θ n, rad.

    Returns
    -------
    (N, 3, 3) float64
        The rotation matrices.
    """
    return Rotation.from_rotvec(np.asarray(rotvec, dtype=np.float64)).as_matrix()
