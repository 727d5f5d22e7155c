"""Frame algebra for a particle seen from S and from a rotating, translating S'.

Each relation of docs/physics.md is written once, here: the G rule (2.1), the derivatives of
b (4.3.1), (7.11), the forward and the inverse (13.3.2a,b,d) problems, the split (7.6a), the
fictitious forces (8.1.8) and the angular momenta (1.9.3).  Arrays are float64 over N samples:
vectors ``(N, 3)`` in S components unless a name says otherwise, rotations ``(N, 3, 3)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

__all__ = [
    "FrameMotion",
    "ParticleMotion",
    "acceleration_split",
    "angular_momentum",
    "catalogue",
    "cross",
    "derived_frame",
    "fictitious_forces",
    "forward",
    "g_rule",
    "inverse",
    "omega_from_attitude",
    "skew",
    "to_S",
    "to_Sp",
    "unskew",
]


def cross(a: Array, b: Array) -> Array:
    """Compute the row-wise cross product ``a × b``.

    Parameters
    ----------
    a, b : (N, 3) float64
        Vectors, any units; any two shapes ending in 3 that broadcast.

    Returns
    -------
    (N, 3) float64
        ``a × b`` row by row, in the product of the inputs' units.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.float64)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def skew(w: Array) -> Array:
    """Build the cross-product matrices ``[w]×``, with ``[w]× x = w × x``.

    Parameters
    ----------
    w : (N, 3) float64
        Vectors (any leading shape).

    Returns
    -------
    (N, 3, 3) float64
        The antisymmetric matrices ``[w]×``.
    """
    w = np.asarray(w, dtype=np.float64)
    out = np.zeros(w.shape[:-1] + (3, 3), dtype=np.float64)
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def unskew(M: Array) -> Array:
    """Extract the vector ``w`` of the antisymmetric part of ``M`` (``M ≈ [w]×``).

    Parameters
    ----------
    M : (N, 3, 3) float64
        Matrices (any leading shape).

    Returns
    -------
    (N, 3) float64
        ``w`` with ``[w]× = (M − Mᵀ) / 2``.
    """
    M = np.asarray(M, dtype=np.float64)
    return 0.5 * np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]],
        axis=-1,
    )


def to_Sp(R: Array, a_S: Array) -> Array:
    """Convert S components of a vector to S' components: ``(a)' = R (a)`` (1.1.2).

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitude, S components -> S' components (rows e'_n in S components).
    a_S : (N, 3) float64
        S components of the vector.

    Returns
    -------
    (N, 3) float64
        S' components, in the units of ``a_S``.
    """
    return np.einsum("nij,nj->ni", R, a_S)


def to_S(R: Array, a_Sp: Array) -> Array:
    """Convert S' components of a vector to S components: ``(a) = Rᵀ (a)'`` (1.1.2).

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitude, S components -> S' components.
    a_Sp : (N, 3) float64
        S' components of the vector.

    Returns
    -------
    (N, 3) float64
        S components, in the units of ``a_Sp``.
    """
    return np.einsum("nji,nj->ni", R, a_Sp)


def omega_from_attitude(R: Array, R_dot: Array) -> tuple[Array, Array]:
    """Compute ω from the attitude and its rate: ``Ṙ Rᵀ = −[ω']×`` (from (1.7.1)).

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitude, S components -> S' components.
    R_dot : (N, 3, 3) float64
        Its time derivative, 1/s.

    Returns
    -------
    omega_S, omega_Sp : (N, 3) float64
        The S and the S' components of ω, rad/s.
    """
    omega_Sp = -unskew(np.einsum("nij,nkj->nik", R_dot, R))
    return to_S(R, omega_Sp), omega_Sp


def g_rule(d_Sp: Array, omega: Array, a: Array) -> Array:
    """Apply the G rule (2.1): ``∂S a = ∂S' a + ω × a``.

    Parameters
    ----------
    d_Sp : (N, 3) float64
        ``∂S' a``, S components, in units of a per second.
    omega : (N, 3) float64
        ω, S components, rad/s.
    a : (N, 3) float64
        The vector a, S components.

    Returns
    -------
    (N, 3) float64
        ``∂S a``, S components.
    """
    return d_Sp + cross(omega, a)


@dataclass(frozen=True)
class FrameMotion:
    """The motion of S' relative to S, in S components.

    Attributes
    ----------
    R : (N, 3, 3) float64
        Attitude, S components -> S' components (1.1.2).
    omega, omega_dot : (N, 3) float64
        ω (rad/s) and ω̇ (rad/s²).
    b, b_S, b_SS : (N, 3) float64
        b (m), ``ḃ_S = ∂S b`` (m/s) and ``b̈_S = ∂S∂S b`` (m/s²).
    """

    R: Array
    omega: Array
    omega_dot: Array
    b: Array
    b_S: Array
    b_SS: Array


@dataclass(frozen=True)
class ParticleMotion:
    """The position and natural derivatives of the particle, in S components.

    Attributes
    ----------
    x, x_d, x_dd : (N, 3) float64
        Position (m), velocity (m/s) and acceleration (m/s²).  For the forward problem
        ``x = r'``, ``x_d = v' = ∂S'r'``, ``x_dd = a' = ∂S'∂S'r'``; for the inverse
        problem ``x = r``, ``x_d = v = ∂S r``, ``x_dd = a = ∂S∂S r``.
    """

    x: Array
    x_d: Array
    x_dd: Array


def derived_frame(frame: FrameMotion) -> dict[str, Array]:
    """Compute b and its six derivatives by (4.3.1), (7.11) and the G rule on ḃ.

    Parameters
    ----------
    frame : FrameMotion
        The frame motion, N samples.

    Returns
    -------
    dict of str to (N, 3) float64
        ``b``, ``b_S``, ``b_Sp``, ``b_SS``, ``b_SSp``, ``b_SpS``, ``b_SpSp``, S components
        (m, m/s, m/s²).
    """
    w, wd, b = frame.omega, frame.omega_dot, frame.b
    b_S, b_SS = frame.b_S, frame.b_SS
    b_Sp = b_S - cross(w, b)  # (4.3.1)
    b_SpSp = b_SS - cross(wd, b) - 2.0 * cross(w, b_S) + cross(w, cross(w, b))  # (7.11)
    return {
        "b": b,
        "b_S": b_S,
        "b_Sp": b_Sp,
        "b_SS": b_SS,
        "b_SSp": g_rule(b_SpSp, w, b_Sp),  # ∂S(ḃ_S') = ∂S'(ḃ_S') + ω×ḃ_S'
        "b_SpS": b_SS - cross(w, b_S),  # ∂S'(ḃ_S) = ∂S(ḃ_S) − ω×ḃ_S
        "b_SpSp": b_SpSp,
    }


def forward(frame: FrameMotion, rp: ParticleMotion) -> dict[str, Array]:
    """Solve the forward problem: every catalogue vector from the motion given in S'.

    Uses (6.1), (6.8a), (6.3a), (6.4) (with (6.8a), this is (6.6a)), (7.2), (7.4), (7.6a),
    (7.7) and the G rule (2.1).

    Parameters
    ----------
    frame : FrameMotion
        The frame motion, N samples.
    rp : ParticleMotion
        r' (m), v' (m/s), a' (m/s²), S components.

    Returns
    -------
    dict of str to (N, 3) float64
        S components keyed by catalogue name: ω, ω̇, b and its derivatives, r, r', the
        four velocities (1.8.4) and the eight accelerations (1.8.5), (1.8.6).
    """
    w, wd = frame.omega, frame.omega_dot
    q = derived_frame(frame)
    r_p, v_p, a_p = rp.x, rp.x_d, rp.x_dd
    w_x_rp = cross(w, r_p)
    w_x_vp = cross(w, v_p)
    out = dict(q)
    out["omega"] = w
    out["omega_dot"] = wd
    out["r"] = q["b"] + r_p  # (6.1)
    out["rp"] = r_p
    out["vp_Sp"] = v_p
    out["vp_S"] = v_p + w_x_rp  # (6.8a)
    out["v_Sp"] = v_p + q["b_Sp"]  # (6.3a)
    out["v_S"] = out["vp_S"] + q["b_S"]  # (6.4)
    out["ap_SpSp"] = a_p
    out["ap_SSp"] = g_rule(a_p, w, v_p)  # ∂S v' = ∂S' v' + ω×v'
    out["ap_SpS"] = a_p + cross(wd, r_p) + w_x_vp  # (7.2)
    out["ap_SS"] = out["ap_SpS"] + w_x_vp + cross(w, w_x_rp)  # (7.4)
    out["a_SpSp"] = a_p + q["b_SpSp"]  # (7.7)
    out["a_SS"] = out["ap_SS"] + q["b_SS"]  # (7.6a)
    out["a_SSp"] = g_rule(out["a_SpSp"], w, out["v_Sp"])  # ∂S v_S' = ∂S' v_S' + ω×v_S'
    # ∂S'∂S r = ∂S'∂S r' + ∂S'∂S b (the transfer through b): no cancellation of the large
    # a and ω×v when b is an orbit radius (G rule form: a − ω×v)
    out["a_SpS"] = out["ap_SpS"] + q["b_SpS"]
    return out


def inverse(frame: FrameMotion, r: ParticleMotion) -> dict[str, Array]:
    """Solve the inverse problem: every catalogue vector from the motion given in S.

    ``r' = r − b``, ``v' = v − ω×r − ḃ_S'``, ``a' = a − ω̇×r − 2ω×v + ω×(ω×r) − b̈_S'``
    (13.3.2a,b,d), then :func:`forward`.

    Parameters
    ----------
    frame : FrameMotion
        The frame motion, N samples.
    r : ParticleMotion
        r (m), v (m/s), a (m/s²), S components.

    Returns
    -------
    dict of str to (N, 3) float64
        As :func:`forward`.
    """
    w, wd = frame.omega, frame.omega_dot
    q = derived_frame(frame)
    r_S, v_S, a_S = r.x, r.x_d, r.x_dd
    r_p = r_S - q["b"]
    v_p = v_S - cross(w, r_S) - q["b_Sp"]
    a_p = a_S - cross(wd, r_S) - 2.0 * cross(w, v_S) + cross(w, cross(w, r_S)) - q["b_SpSp"]
    return forward(frame, ParticleMotion(r_p, v_p, a_p))


def acceleration_split(
    omega: Array, omega_dot: Array, rp: Array, vp: Array, b_SS: Array
) -> dict[str, Array]:
    """Split a by (7.6a): ``a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S``.

    Parameters
    ----------
    omega, omega_dot : (N, 3) float64
        ω (rad/s) and ω̇ (rad/s²), S components.
    rp, vp : (N, 3) float64
        r' (m) and v' (m/s), S components.
    b_SS : (N, 3) float64
        b̈_S (m/s²), S components.

    Returns
    -------
    dict of str to (N, 3) float64
        The terms beyond a', m/s², S components, in the order of the equation: ``euler`` =
        ω̇×r', ``coriolis`` = 2ω×v', ``centripetal`` = ω×(ω×r'), ``frame`` = b̈_S.
    """
    return {
        "euler": cross(omega_dot, rp),
        "coriolis": 2.0 * cross(omega, vp),
        "centripetal": cross(omega, cross(omega, rp)),
        "frame": b_SS,
    }


def fictitious_forces(
    mass: float, omega: Array, omega_dot: Array, rp: Array, vp: Array, b_SS: Array
) -> dict[str, Array]:
    """Compute the fictitious forces of (8.1.8): frame, centrifugal, Coriolis, Euler.

    ``m a' = F + F_frame + F_centrifugal + F_coriolis + F_euler`` with
    ``F_frame = −m b̈_S``, ``F_centrifugal = −m ω×(ω×r')``, ``F_coriolis = −2m ω×v'``,
    ``F_euler = −m ω̇×r'``.

    Parameters
    ----------
    mass : float
        m, kg.
    omega, omega_dot : (N, 3) float64
        ω (rad/s) and ω̇ (rad/s²), S components.
    rp, vp : (N, 3) float64
        r' (m) and v' (m/s), S components.
    b_SS : (N, 3) float64
        b̈_S (m/s²), S components.

    Returns
    -------
    dict of str to (N, 3) float64
        ``F_frame``, ``F_centrifugal``, ``F_coriolis``, ``F_euler``, N, S components.
    """
    return {
        "F_frame": -mass * b_SS,
        "F_centrifugal": -mass * cross(omega, cross(omega, rp)),
        "F_coriolis": -2.0 * mass * cross(omega, vp),
        "F_euler": -mass * cross(omega_dot, rp),
    }


def angular_momentum(mass: float, r: Array, v: Array) -> Array:
    """Compute ``L = r × m v`` about the origin of the frame whose derivative v is (1.9.3).

    Parameters
    ----------
    mass : float
        m, kg.
    r, v : (N, 3) float64
        Position (m) and velocity (m/s), in one basis.

    Returns
    -------
    (N, 3) float64
        L, kg m²/s, in the basis of the inputs.
    """
    return mass * cross(r, v)


def catalogue(frame: FrameMotion, motion: ParticleMotion, *, problem: str = "forward",
              mass: float | None = None, L: Array | None = None,
              force: Array | None = None) -> dict[str, Array]:
    """The catalogue of one stretch of samples, S components, (N, 3) each: the frame's and
    the particle's vectors by :func:`forward` (``motion`` = r', v', a', natural in S') or
    :func:`inverse` (``motion`` = r, v, a, natural in S); with a ``mass``, the angular
    momenta ``L`` (default ``r × m v``) and ``L' = r' × m v'`` (1.9.3); with a ``force``
    F, F and the fictitious forces (8.1.8)."""
    if problem not in ("forward", "inverse"):
        raise ValueError(f"problem must be 'forward' or 'inverse', got {problem!r}")
    vec = forward(frame, motion) if problem == "forward" else inverse(frame, motion)
    if mass is not None:
        m = float(mass)
        vec["L"] = angular_momentum(m, vec["r"], vec["v_S"]) if L is None else L
        vec["Lp"] = angular_momentum(m, vec["rp"], vec["vp_Sp"])
        if force is not None:
            vec["F"] = force
            vec.update(fictitious_forces(m, vec["omega"], vec["omega_dot"], vec["rp"],
                                         vec["vp_Sp"], vec["b_SS"]))
    return vec
