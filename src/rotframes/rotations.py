"""Rotation matrices, Euler angles and quaternions: every conversion of rotframes, once.

Conventions (docs/physics.md): ``R`` maps S components to S' components, ``(a)' = R (a)``,
its rows are the S' basis vectors in S components (1.1.2); ``Q = R⁻¹ = Rᵀ`` (body -> S, its
columns the e'_n).  Goldstein z-x-z Euler angles (φ, θ, ψ): ``Q = Rz(φ) Rx(θ) Rz(ψ)``,
``R = Rz(−ψ) Rx(−θ) Rz(−φ)`` (H.3.1, H.3.9).  Quaternions are scalar first, (w, x, y, z),
except :func:`quat_from_R`, which gives Foxglove's (x, y, z, w).  Names read
``<to>_from_<from>``.  The closed forms are written with numpy (their rounding is part of
the logged values); :func:`quat_from_R` and :func:`R_from_rotvec` use scipy's ``Rotation``.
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
    """Active rotation matrices Rz(φ) (A.1), shape (N, 3, 3)."""
    c, s = np.cos(phi), np.sin(phi)
    out = np.zeros(np.shape(phi) + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def Rx(theta: Array) -> Array:
    """Active rotation matrices Rx(θ) (A.1), shape (N, 3, 3)."""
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
    """``R = Rz(−ψ) Rx(−θ) Rz(−φ)`` (H.3.9), shape (N, 3, 3); its rows are e'_n (H.3.12)."""
    return np.einsum("nij,njk,nkl->nil", Rz(-np.asarray(psi)), Rx(-np.asarray(theta)),
                     Rz(-np.asarray(phi)))


def euler_zxz_from_R(R: Array) -> tuple[Array, Array, Array]:
    """z-x-z Euler angles (φ, θ, ψ), each (N,), of rotations R (N, 3, 3) (H.3.12), φ and ψ
    unwrapped in time.

    From the third row ``(sθ sφ, −sθ cφ, cθ)`` and third column ``(sψ sθ, cψ sθ, cθ)``.
    """
    theta = np.arctan2(np.hypot(R[:, 2, 0], R[:, 2, 1]), R[:, 2, 2])
    phi = np.unwrap(np.arctan2(R[:, 2, 0], -R[:, 2, 1]))
    psi = np.unwrap(np.arctan2(R[:, 0, 2], R[:, 1, 2]))
    return phi, theta, psi


# -- quaternions ---------------------------------------------------------------------------
# Q_entries is written with component arithmetic only, so that one function serves both the
# scalar right-hand side inside solve_ivp (Python floats: fast) and the vectorised output.
def Q_entries(w: Any, x: Any, y: Any, z: Any) -> tuple[tuple[Any, Any, Any], ...]:
    """The entries of Q (body -> S) of a unit quaternion (w, x, y, z), row by row (floats or
    arrays)."""
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def Q_from_quat(q: Array) -> Array:
    """Rotation matrices Q (body -> S, columns e'_n), (N, 3, 3), of unit quaternions
    q = (w, x, y, z), (N, 4)."""
    return np.stack([np.stack(row, axis=-1) for row in Q_entries(*q.T)], axis=-2)


def quat_mul(a: Array, b: Array) -> Array:
    """Quaternion products a ⊗ b of (..., 4) arrays (w, x, y, z)."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_from_euler_zxz(phi: float, theta: float, psi: float) -> Array:
    """The unit quaternion (w, x, y, z), shape (4,), of ``Q = Rz(φ) Rx(θ) Rz(ψ)`` (H.3.1)."""
    qz1 = np.array([math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)])
    qx = np.array([math.cos(theta / 2), math.sin(theta / 2), 0.0, 0.0])
    qz2 = np.array([math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2)])
    return quat_mul(quat_mul(qz1, qx), qz2)


def quat_from_R(M: Array) -> Array:
    """(N, 4) unit quaternions (x, y, z, w), w >= 0, of (N, 3, 3) rotation matrices M (the
    rotation M applies; scipy's ``Rotation.from_matrix``)."""
    q = Rotation.from_matrix(np.asarray(M, dtype=np.float64)).as_quat()
    return q * np.where(q[:, 3:] < 0, -1.0, 1.0)


def R_from_rotvec(rotvec: Array) -> Array:
    """``exp([θ n]×)``, (N, 3, 3), of rotation vectors θ n (N, 3) (Rodrigues; scipy)."""
    return Rotation.from_rotvec(np.asarray(rotvec, dtype=np.float64)).as_matrix()
