"""Prescribed z-x-z Euler-angle motions: H1 (App. H) and G0, the flying camera (§4.8).

R follows from the angles by (H.3.9) (:mod:`rotframes.rotations`), ω from their rates in S
(H.4.4) and S' components (H.4.7), ω̇ as the exact derivative of (H.4.4) (the same vector in
both frames, (2.6)).  The rigid-body and custom scenarios use these helpers too.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotframes.display import Display, Line, StoryPlot
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, to_S
from rotframes.rotations import R_from_euler_zxz
from rotframes.run import Run
from rotframes.scenarios.base import (
    Param,
    build_run,
    make_meta,
    register,
    stack3,
)

__all__ = [
    "euler_frame",
    "euler_omega",
    "euler_omega_Sp",
    "h1_angles",
]


def euler_omega(angles: tuple[Array, Array, Array], rates: tuple[Array, Array, Array],
                accels: tuple[Array, Array, Array]) -> tuple[Array, Array]:
    """Compute ω (H.4.4) and ω̇ = d/dt of (H.4.4) from the Euler angles, in S components.

    ``ω = φ̇ ẑ + θ̇ ξ̂' + ψ̇ ẑ'`` (H.4.1-2): ``ωx = ψ̇ sθ sφ + θ̇ cφ``, ``ωy = −ψ̇ sθ cφ + θ̇ sφ``,
    ``ωz = ψ̇ cθ + φ̇`` (H.4.4).

    Parameters
    ----------
    angles, rates, accels : tuple of 3 (N,) float64
        (φ, θ, ψ) in rad, their rates in rad/s and second derivatives in rad/s².

    Returns
    -------
    omega, omega_dot : (N, 3) float64
        ω (rad/s) and ω̇ (rad/s²), S components.
    """
    phi, theta, _ = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in angles)
    dphi, dtheta, dpsi = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in rates)
    ddphi, ddtheta, ddpsi = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in accels)
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    n = np.broadcast_shapes(phi.shape, theta.shape, dphi.shape, dtheta.shape, dpsi.shape)[0]
    omega = stack3(dpsi * st * sp + dtheta * cp, -dpsi * st * cp + dtheta * sp,
                   dpsi * ct + dphi, n)
    omega_dot = stack3(
        ddpsi * st * sp + dpsi * dtheta * ct * sp + dpsi * st * dphi * cp
        + ddtheta * cp - dtheta * dphi * sp,
        -ddpsi * st * cp - dpsi * dtheta * ct * cp + dpsi * st * dphi * sp
        + ddtheta * sp + dtheta * dphi * cp,
        ddpsi * ct - dpsi * dtheta * st + ddphi,
        n,
    )
    return omega, omega_dot


def euler_omega_Sp(angles: tuple[Array, Array, Array],
                   rates: tuple[Array, Array, Array]) -> Array:
    """Compute the S' components of ω from the angle rates (H.4.7) = (H.5.25) = (H.6.15).

    ``ω'x = φ̇ sθ sψ + θ̇ cψ``, ``ω'y = φ̇ sθ cψ − θ̇ sψ``, ``ω'z = φ̇ cθ + ψ̇``.

    Parameters
    ----------
    angles, rates : tuple of 3 (N,) float64
        (φ, θ, ψ) in rad and their rates in rad/s.

    Returns
    -------
    (N, 3) float64
        (ω)', rad/s.
    """
    _, theta, psi = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in angles)
    dphi, dtheta, dpsi = (np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in rates)
    st, ct, ss, cs = np.sin(theta), np.cos(theta), np.sin(psi), np.cos(psi)
    n = np.broadcast_shapes(theta.shape, psi.shape, dphi.shape, dtheta.shape, dpsi.shape)[0]
    return stack3(dphi * st * ss + dtheta * cs, dphi * st * cs - dtheta * ss, dphi * ct + dpsi,
                  n)


def euler_frame(angles: tuple[Array, Array, Array], rates: tuple[Array, Array, Array],
                accels: tuple[Array, Array, Array], b: Array | None = None,
                b_S: Array | None = None, b_SS: Array | None = None) -> FrameMotion:
    """Build the frame motion of an Euler-angle attitude (H.3.9), (H.4.4) and a boom b(t).

    Parameters
    ----------
    angles, rates, accels : tuple of 3 (N,) float64
        (φ, θ, ψ) in rad, their rates (rad/s) and second derivatives (rad/s²).
    b, b_S, b_SS : (N, 3) float64, optional
        b (m), ḃ_S (m/s), b̈_S (m/s²), S components; default zero (common origin, Special
        Cases #1 and #2 at once).

    Returns
    -------
    FrameMotion
    """
    R = R_from_euler_zxz(*angles)
    omega, omega_dot = euler_omega(angles, rates, accels)
    zero = np.zeros_like(omega)
    return FrameMotion(R=R, omega=omega, omega_dot=omega_dot,
                       b=zero if b is None else b, b_S=zero if b_S is None else b_S,
                       b_SS=zero if b_SS is None else b_SS)


def h1_angles(t: Array) -> tuple[tuple[Array, Array, Array], ...]:
    """Compute the App. H test drive and its exact derivatives.

    φ = 0.3 + 0.7t + 0.2t², θ = 0.5 + 0.3 sin 2t, ψ = −0.4t + 0.1t³.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.

    Returns
    -------
    angles, rates, accels : tuple of 3 (N,) float64
        (φ, θ, ψ) in rad, rad/s and rad/s².
    """
    angles = (0.3 + 0.7 * t + 0.2 * t**2, 0.5 + 0.3 * np.sin(2 * t), -0.4 * t + 0.1 * t**3)
    rates = (0.7 + 0.4 * t, 0.6 * np.cos(2 * t), -0.4 + 0.3 * t**2)
    accels = (np.full_like(t, 0.4), -1.2 * np.sin(2 * t), 0.6 * t)
    return angles, rates, accels


def marker_h1(t: Array) -> tuple[Array, Array, Array]:
    """Compute the marker r' = (2 − t, sin t, cos(2t)/3) and its S' derivatives v', a'.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.

    Returns
    -------
    rp, vp, ap : (N, 3) float64
        r' (m), v' (m/s), a' (m/s²), S' components.
    """
    n = t.shape[0]
    rp = stack3(2.0 - t, np.sin(t), np.cos(2 * t) / 3.0, n)
    vp = stack3(-1.0, np.cos(t), -2.0 * np.sin(2 * t) / 3.0, n)
    ap = stack3(0.0, -np.sin(t), -4.0 * np.cos(2 * t) / 3.0, n)
    return rp, vp, ap


def _marker(t: Array, fixed: bool, xp: float, yp: float, zp: float
            ) -> tuple[Array, Array, Array]:
    n = t.shape[0]
    if fixed:
        return stack3(xp, yp, zp, n), np.zeros((n, 3)), np.zeros((n, 3))
    return marker_h1(t)


def _euler_scalars(angles: tuple[Array, ...], rates: tuple[Array, ...]) -> dict[str, Array]:
    names = ("phi", "theta", "psi")
    out = {k: np.asarray(a, dtype=np.float64) for k, a in zip(names, angles, strict=True)}
    out.update({f"{k}_dot": np.asarray(a, dtype=np.float64)
                for k, a in zip(names, rates, strict=True)})
    return out


_MARKER_PARAMS = (
    Param("fixed", False, "", "hold the marker fixed in S' at (xp, yp, zp) instead of the "
          "moving test marker r' = (2 − t, sin t, cos(2t)/3)", kind="bool"),
    Param("xp", 1.0, "m", "x'-component of the fixed marker r' (when fixed = true)"),
    Param("yp", 0.0, "m", "y'-component of the fixed marker r' (when fixed = true)"),
    Param("zp", 0.5, "m", "z'-component of the fixed marker r' (when fixed = true)"),
    Param("mass", 1.0, "kg", "particle mass m", positive=True),
)



#: The prescribed motion of S' told by its z-x-z Euler angles (docs/viewer.md).
EULER_DISPLAY = Display(
    story=(StoryPlot("euler", "Euler angles φ, θ, ψ of S' (zxz)", "deg",
                     (Line("φ", "scalar:phi"), Line("θ", "scalar:theta"),
                      Line("ψ", "scalar:psi"))),),
    units={"phi": "rad", "theta": "rad", "psi": "rad", "phi_dot": "rad/s",
           "theta_dot": "rad/s", "psi_dot": "rad/s"},
)

@register(
    "euler-angles",
    display=EULER_DISPLAY,
    params=_MARKER_PARAMS,
    section="H1: App. H (H.3.9, H.4.4, H.4.7)",
    summary="prescribed z-x-z Euler angles (App. H test drive), ω from the angle rates, b = 0",
    t_end=3.0,
    steps=601,
)
def euler_angles(t: Array, *, fixed: bool, xp: float, yp: float, zp: float,
                 mass: float) -> Run:
    """Simulate H1: the App. H Euler-angle drive with a marker in S'.

    φ = 0.3 + 0.7t + 0.2t², θ = 0.5 + 0.3 sin 2t, ψ = −0.4t + 0.1t³; R (H.3.9), ω (H.4.4),
    ω̇ its exact derivative; the marker r' = (2 − t, sin t, cos(2t)/3) in S' (or fixed);
    b = 0 (Special Cases #1 and #2).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "euler-angles").

    Returns
    -------
    Run
    """
    angles, rates, accels = h1_angles(t)
    frame = euler_frame(angles, rates, accels)
    rp, vp, ap = _marker(t, fixed, xp, yp, zp)
    motion = ParticleMotion(*(to_S(frame.R, x) for x in (rp, vp, ap)))
    params: dict[str, Any] = {"fixed": fixed, "xp": xp, "yp": yp, "zp": zp, "mass": mass}
    meta = make_meta(params, mass=mass, special_case="SC1+SC2", inertial=True,
                     conserved={}, euler_zxz=["phi", "theta", "psi"])
    return build_run(t, frame, motion, meta, scalars=_euler_scalars(angles, rates))


def flying_camera_boom(t: Array) -> tuple[Array, Array, Array]:
    """Compute the boom b_S = (1 + cos t, sin(3t)/2, t²/5) and its exact S derivatives (§4.8).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.

    Returns
    -------
    b, b_S, b_SS : (N, 3) float64
        b (m), ḃ_S (m/s), b̈_S (m/s²), S components.
    """
    n = t.shape[0]
    b = stack3(1.0 + np.cos(t), np.sin(3 * t) / 2.0, t**2 / 5.0, n)
    b_S = stack3(-np.sin(t), 1.5 * np.cos(3 * t), 0.4 * t, n)
    b_SS = stack3(-np.cos(t), -4.5 * np.sin(3 * t), 0.4, n)
    return b, b_S, b_SS


@register(
    "flying-camera",
    display=EULER_DISPLAY,
    params=_MARKER_PARAMS,
    section="G0: §4.8, §§6-7 (Special Case #2)",
    summary="a camera platform on a boom b(t) with its own Euler-angle attitude: every frame "
            "term non-zero",
    t_end=3.0,
    steps=601,
)
def flying_camera(t: Array, *, fixed: bool, xp: float, yp: float, zp: float,
                  mass: float) -> Run:
    """Simulate G0, the flying camera: the H1 attitude on a moving boom.

    Q from the H1 Euler functions (H.3.9), b_S = (1 + cos t, sin(3t)/2, t²/5),
    r'_S' = (2 − t, sin t, cos(2t)/3); ḃ_S' and b̈_S' ≠ 0 exercise (6.6c), (7.6b), (7.11),
    (7.12).  Special Case #2 (4.5.2): b(t) and ω(t) are independent drives.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "flying-camera").

    Returns
    -------
    Run
    """
    angles, rates, accels = h1_angles(t)
    frame = euler_frame(angles, rates, accels, *flying_camera_boom(t))
    rp, vp, ap = _marker(t, fixed, xp, yp, zp)
    motion = ParticleMotion(*(to_S(frame.R, x) for x in (rp, vp, ap)))
    params: dict[str, Any] = {"fixed": fixed, "xp": xp, "yp": yp, "zp": zp, "mass": mass}
    meta = make_meta(params, mass=mass, special_case="SC2", inertial=True,
                     conserved={})
    return build_run(t, frame, motion, meta, scalars=_euler_scalars(angles, rates))
