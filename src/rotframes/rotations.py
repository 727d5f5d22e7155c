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
    """Compute the z-x-z Euler angles of attitudes R (H.3.12) that rebuild R.

    θ and φ come from the third row ``(sθ sφ, −sθ cφ, cθ)``; ψ from the first column of
    ``R Rz(φ) = Rz(−ψ) Rx(−θ)``, so ψ fits the φ chosen even where φ is ill-determined,
    and ``R_from_euler_zxz(φ, θ, ψ)`` gives R back to rounding.  Where sθ vanishes (gimbal
    lock: only φ ± ψ is defined) φ is continued from the nearest sample that determines it
    (0 if none does) and ψ takes the rest.

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitudes, S components -> S' components, in time order.

    Returns
    -------
    phi, theta, psi : (N,) float64
        φ, θ, ψ, rad; θ in [0, π], φ and ψ unwrapped in time.
    """
    R = np.asarray(R, dtype=np.float64)
    s_theta = np.hypot(R[:, 2, 0], R[:, 2, 1])
    theta = np.arctan2(s_theta, R[:, 2, 2])
    phi = np.arctan2(R[:, 2, 0], -R[:, 2, 1])
    locked = s_theta < GIMBAL_LOCK
    if locked.any():
        free = np.flatnonzero(~locked)
        if free.size == 0:
            phi = np.zeros_like(phi)
        else:
            idx = np.arange(phi.shape[0])
            nearest = free[np.clip(np.searchsorted(free, idx), 0, free.size - 1)]
            before = free[np.clip(np.searchsorted(free, idx) - 1, 0, free.size - 1)]
            nearest = np.where(np.abs(before - idx) < np.abs(nearest - idx), before, nearest)
            phi = np.where(locked, phi[nearest], phi)
    A = np.einsum("nij,njk->nik", R, Rz(phi))  # = Rz(−ψ) Rx(−θ): first column (cψ, −sψ, 0)
    psi = np.unwrap(np.arctan2(-A[:, 1, 0], A[:, 0, 0]))
    return np.unwrap(phi), theta, psi


#: sθ below which R's third row is rounding only, so φ is not determined by R (gimbal lock
#: of (H.3.9)); above it φ may be inaccurate, but ψ is fitted to it and R is rebuilt.
GIMBAL_LOCK = 4 * float(np.finfo(np.float64).eps)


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


#: Margins inside scipy's orthogonality test of ``from_matrix`` (``np.isclose(M Mᵀ, I,
#: atol=1e-12)``, i.e. |g_ij| <= 1e-12 off the diagonal and |g_ii - 1| <= 1e-12 + 1e-5 on
#: it): a matrix this close is orthogonal to scipy whatever the rounding of M Mᵀ (~1e-16), so
#: scipy converts it as it is, with the arithmetic :func:`_quat_from_orthogonal` repeats.
_OFF_DIAGONAL, _DIAGONAL = 0.5e-12, 0.5e-5


def _quat_from_orthogonal(M: Array) -> Array:
    """Quaternions (x, y, z, w) of orthogonal M, scipy's ``from_matrix`` operation for operation.

    The largest of (M₀₀, M₁₁, M₂₂, tr M) (the first of equals) picks the case, the case's
    four sums give q up to scale, and q is divided by ``sqrt(q₀² + q₁² + q₂² + q₃²)``
    summed in that order: the same IEEE operations in the same order as scipy's, so the
    same bits (tested against scipy in ``tests/test_rotations.py``).

    Parameters
    ----------
    M : (N, 3, 3) float64
        Orthogonal matrices with det +1.

    Returns
    -------
    (N, 4) float64
        Unit quaternions, not made w >= 0.
    """
    m = [[M[:, a, b] for b in range(3)] for a in range(3)]
    trace = m[0][0] + m[1][1] + m[2][2]
    choice = np.argmax(np.stack([m[0][0], m[1][1], m[2][2], trace], axis=1), axis=1)
    q = np.empty((len(M), 4))
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        sel = choice == i
        if sel.any():
            q[sel, i] = (1 - trace[sel]) + 2 * m[i][i][sel]
            q[sel, j] = m[j][i][sel] + m[i][j][sel]
            q[sel, k] = m[k][i][sel] + m[i][k][sel]
            q[sel, 3] = m[k][j][sel] - m[j][k][sel]
    sel = choice == 3
    q[sel, 0] = m[2][1][sel] - m[1][2][sel]
    q[sel, 1] = m[0][2][sel] - m[2][0][sel]
    q[sel, 2] = m[1][0][sel] - m[0][1][sel]
    q[sel, 3] = 1 + trace[sel]
    norm = np.sqrt(q[:, 0] * q[:, 0] + q[:, 1] * q[:, 1] + q[:, 2] * q[:, 2]
                   + q[:, 3] * q[:, 3])
    return q / norm[:, None]


def _clearly_orthogonal(M: Array) -> Array:
    """(N,) bool: M Mᵀ within :data:`_OFF_DIAGONAL`/:data:`_DIAGONAL` of I and det M > 0."""
    m = [[M[:, a, b] for b in range(3)] for a in range(3)]

    def gram(i: int, k: int) -> Array:  # (M Mᵀ)_ik = (M Mᵀ)_ki
        return m[i][0] * m[k][0] + m[i][1] * m[k][1] + m[i][2] * m[k][2]

    ok = np.abs(gram(0, 0) - 1) <= _DIAGONAL
    for i, k in ((1, 1), (2, 2)):
        ok &= np.abs(gram(i, k) - 1) <= _DIAGONAL
    for i, k in ((0, 1), (0, 2), (1, 2)):
        ok &= np.abs(gram(i, k)) <= _OFF_DIAGONAL
    # orthogonal: det = ±1, so the sign of the triple product is beyond doubt
    det = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
           - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
           + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    return ok & (det > 0.5)


def quat_from_R(M: Array) -> Array:
    """Compute the unit quaternions of the rotations M applies (scipy's ``from_matrix``).

    Bit for bit scipy's: matrices orthogonal to scipy's test with a margin take
    :func:`_quat_from_orthogonal` (vectorised, ~5x faster), every other one scipy itself
    (its orthogonalisation, its error for det <= 0).

    Parameters
    ----------
    M : (N, 3, 3) float64
        Rotation matrices.

    Returns
    -------
    (N, 4) float64
        Quaternions (x, y, z, w), Foxglove's order, with w >= 0.
    """
    M = np.asarray(M, dtype=np.float64)
    fast = _clearly_orthogonal(M)
    if fast.all():
        q = _quat_from_orthogonal(M)
    else:
        q = np.empty((len(M), 4))
        q[fast] = _quat_from_orthogonal(M[fast])
        q[~fast] = Rotation.from_matrix(M[~fast]).as_quat()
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
