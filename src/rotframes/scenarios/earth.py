"""The Earth scenario E1 (§4.7, §8.5) and the Earth frame the other families share.

S is Earth-centred and inertial, S' sits on the surface at latitude α with ENU (or, for the
Foucault pendulum, NED) axes, Special Case #1 (4.4).  ``mode=rest`` is a closed form,
``mode=drop`` is integrated (DOP853); geometry, force models and expected figures are in
docs/scenarios.md, "earth-surface".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rotframes.display import Display, Line, StoryPlot
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, cross, to_S
from rotframes.run import Run
from rotframes.scenarios.base import (
    Param,
    build_run,
    make_meta,
    register,
    stack3,
)
from rotframes.scenarios.ode import integrate, integration_meta

SIDEREAL_OMEGA = 2.0 * math.pi / (23.9344699 * 3600.0)  # (C.5.35)


def _view(R_E: float) -> dict[str, Any]:
    """Display hints (``meta["view"]``): S' is the ENU ground frame, the globe turns with it."""
    return {"coordinates": {"S": "z-up", "Sp": "ENU"}, "globe": {"radius": R_E, "frame": "Sp"}}


def earth_frame(t: Array, omega: float, latitude: float, lambda0: float, radius: float,
                axes: str = "ENU") -> FrameMotion:
    """Build the Earth frame: S' at a latitude, turning with the Earth about e3.

    b = radius û, ω = ω e3, Special Case #1: ḃ_S = ω×b, b̈_S = ω×(ω×b) (7.13).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    omega : float
        The Earth's rate ω, rad/s.
    latitude, lambda0 : float
        Latitude α and longitude λ(0) of the S' origin, rad.
    radius : float
        |b|, m.
    axes : {"ENU", "NED"}
        ``"ENU"`` (E1): e'1 east, e'2 north, e'3 up.  ``"NED"`` (P3): e'1 north, e'2 east,
        e'3 down (Q has columns N, E, D; docs/scenarios.md, "foucault").

    Returns
    -------
    FrameMotion
    """
    n = t.shape[0]
    lam = lambda0 + omega * t
    cl, sl = np.cos(lam), np.sin(lam)
    ca, sa = math.cos(latitude), math.sin(latitude)
    up = stack3(ca * cl, ca * sl, sa, n)
    east = stack3(-sl, cl, 0.0, n)
    north = stack3(-sa * cl, -sa * sl, ca, n)
    rows = (east, north, up) if axes == "ENU" else (north, east, -up)
    R = np.stack(rows, axis=1)
    w = stack3(0.0, 0.0, omega, n)
    b = radius * up
    b_S = cross(w, b)
    return FrameMotion(R=R, omega=w, omega_dot=np.zeros((n, 3)), b=b, b_S=b_S,
                       b_SS=cross(w, b_S))


def omega_Sp(omega: float, latitude: float, axes: str = "ENU") -> tuple[float, float, float]:
    """Return the S' components of ω: ENU ω(0, cosα, sinα); NED ω(sinβ, 0, −cosβ) (C.6.2).

    Parameters
    ----------
    omega : float
        ω, rad/s.
    latitude : float
        α, rad (β = π/2 − α is the colatitude).
    axes : {"ENU", "NED"}

    Returns
    -------
    tuple of 3 float
        (ω)', rad/s.
    """
    ca, sa = math.cos(latitude), math.sin(latitude)
    return (0.0, omega * ca, omega * sa) if axes == "ENU" else (omega * ca, 0.0, -omega * sa)


def _cross_c(a: tuple[Any, Any, Any], b: tuple[Any, Any, Any]) -> tuple[Any, Any, Any]:
    """Return the component-wise cross product (of floats or of (N,) arrays)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _drop_t_end(p: dict[str, Any]) -> float:
    if p["mode"] == "rest":
        return 86400.0
    return math.sqrt(2.0 * p["h"] / p["g"]) if p["h"] > 0 else 1.0



#: The eastward deflection of a dropped particle against (8.5.7), and its fall.
EARTH_DISPLAY = Display(
    story=(StoryPlot("deflection", "eastward deflection vs ω g t³ cos(latitude)/3", "m",
                     (Line("east of the drop point", "scalar:east", 2.5),
                      Line("ω g t³ cos(latitude)/3 (8.5.7)", "scalar:east_estimate", 1.5)),
                     compare=True),
           StoryPlot("height", "height above the ground", "m",
                     (Line("height", "scalar:height"),))),
    units={"east": "m", "north": "m", "height": "m", "east_estimate": "m"},
)

@register(
    "earth-surface",
    display=EARTH_DISPLAY,
    params=(
        Param("mode", "drop", "", "rest: particle at rest on the ground (8.5.6); drop: "
              "released from rest at height h (8.5.7)", kind="choice",
              choices=("rest", "drop")),
        Param("latitude_deg", 45.0, "deg", "latitude α of the S' origin (β = 90° − α)",
              bounds=(-90.0, 90.0)),
        Param("lambda0", 0.0, "rad", "longitude λ0 of the S' origin at t = 0"),
        Param("omega_E", 7.27e-5, "rad/s", "Earth's rotation rate ω (8.5.9)"),
        Param("R_E", 6.37e6, "m", "Earth radius R_E = |b| (8.5.9)", positive=True),
        Param("g", 9.8, "m/s²", "g0 = GM_E/R_E² (8.5.9); with g_model=uniform the constant "
              "effective g of (8.5.7)", positive=True),
        Param("h", 100.0, "m", "drop height above the S' origin (mode=drop)",
              nonnegative=True),
        Param("g_model", "uniform", "", "uniform: constant g along −e'3 (8.5.7); central: "
              "exact −GM r/|r|³ with GM = g R_E² plus explicit centrifugal terms",
              kind="choice", choices=("uniform", "central")),
        Param("mass", 1.0, "kg", "particle mass m", positive=True),
    ),
    section="E1: §4.7, §8.5",
    summary="a particle at rest on the rotating Earth, or dropped (eastward deflection)",
    t_end=_drop_t_end,
)
def earth_surface(t: Array, *, mode: str, latitude_deg: float, lambda0: float,
                  omega_E: float, R_E: float, g: float, h: float, g_model: str,
                  mass: float) -> Run:
    """Simulate E1: the rest case (8.5.6-9) in closed form, or the integrated drop (8.5.7).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "earth-surface").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    alpha = math.radians(latitude_deg)
    frame = earth_frame(t, omega_E, alpha, lambda0, R_E, "ENU")
    params = {"mode": mode, "latitude_deg": latitude_deg, "lambda0": lambda0,
              "omega_E": omega_E, "R_E": R_E, "g": g, "h": h, "g_model": g_model,
              "mass": mass}
    if mode == "rest":
        zero = np.zeros((n, 3))
        motion = ParticleMotion(zero, zero, zero)
        w, b = frame.omega, frame.b
        centripetal = cross(w, cross(w, b))  # a = ω×(ω×b), (8.5.6)
        g0_vec = -g * b / R_E
        g_eff = g0_vec - centripetal  # (8.5.6)
        tilt = np.arccos(np.clip(-np.einsum("ni,ni->n", g_eff, b) /
                                 (np.linalg.norm(g_eff, axis=1) * R_E), -1.0, 1.0))
        scalars = {"delta_g": np.linalg.norm(centripetal, axis=1),  # |g − g0|, (8.5.8)
                   "g_eff": np.linalg.norm(g_eff, axis=1), "plumb_tilt": tilt}
        meta = make_meta(params, mass=mass, view=_view(R_E), special_case="SC1", inertial=True,
            force_model="F = m a: the central pull −m g0 û plus the support force "
                        "m g0 û + m ω×(ω×b) that holds the particle at rest (8.5.5-6)",
            force_physical=True,
            conserved={"radius": "norm(r)", "speed": "norm(v_S)", "L_z": "L[2]",
                       "height": "Sp_rp[2]"},
        )
        return build_run(t, frame, motion, meta, force=mass * centripetal, scalars=scalars)

    wx, wy, wz = omega_Sp(omega_E, alpha, "ENU")
    w_c = (wx, wy, wz)
    GM = g * R_E * R_E

    def rhs(_t: float, y: Array) -> Array:
        r_c = (y[0], y[1], y[2])
        v_c = (y[3], y[4], y[5])
        cx, cy, cz = _cross_c(w_c, v_c)
        if g_model == "uniform":  # (8.5.7): a' = g − 2ω×v'
            ax, ay, az = -2.0 * cx, -2.0 * cy, -g - 2.0 * cz
        else:  # a' = −GM r/|r|³ − ω×(ω×r) − 2ω×v', r = b + r', (8.1.8) with SC#1
            rl = (r_c[0], r_c[1], r_c[2] + R_E)
            k = -GM / (rl[0] * rl[0] + rl[1] * rl[1] + rl[2] * rl[2]) ** 1.5
            wr = _cross_c(w_c, rl)
            wwr = _cross_c(w_c, wr)
            ax = k * rl[0] - wwr[0] - 2.0 * cx
            ay = k * rl[1] - wwr[1] - 2.0 * cy
            az = k * rl[2] - wwr[2] - 2.0 * cz
        return np.array([y[3], y[4], y[5], ax, ay, az])

    scale = max(h, 1.0)
    vscale = math.sqrt(2.0 * g * scale)
    atol = np.array([scale] * 3 + [vscale] * 3) * 1e-13
    Y = integrate(rhs, np.array([0.0, 0.0, h, 0.0, 0.0, 0.0]), t, atol=atol)
    A = rhs(0.0, Y)
    rp_Sp, vp_Sp, ap_Sp = Y[0:3].T, Y[3:6].T, A[3:6].T
    motion = ParticleMotion(to_S(frame.R, rp_Sp), to_S(frame.R, vp_Sp), to_S(frame.R, ap_Sp))
    r = frame.b + motion.x
    w = frame.omega
    if g_model == "uniform":
        g_vec = to_S(frame.R, stack3(0.0, 0.0, -g, n))
        force = mass * (g_vec + cross(w, cross(w, r)))
        force_model = ("F = m g + m ω×(ω×r): the force implied by the uniform effective g "
                       "of (8.5.7), which absorbs the frame and r' centrifugal terms; the "
                       "integrated model is a' = g − 2ω×v'")
        conserved = {"jacobi": "0.5*m*dot(vp_Sp,vp_Sp) + m*g*Sp_rp[2]"}
    else:
        rn = np.linalg.norm(r, axis=1)
        force = -mass * GM * r / rn[:, None] ** 3
        force_model = "F = −G M_E m r/|r|³ with G M_E = g R_E² (exact central gravity)"
        conserved = {
            "jacobi": "0.5*m*dot(vp_Sp,vp_Sp) - m*g*R_E**2/norm(r)"
                      " - 0.5*m*dot(cross(omega,r),cross(omega,r))",
            "L_x": "L[0]", "L_y": "L[1]", "L_z": "L[2]",
        }
    scalars = {"east": rp_Sp[:, 0], "north": rp_Sp[:, 1], "height": rp_Sp[:, 2],
               "east_estimate": omega_E * g * t ** 3 * math.cos(alpha) / 3.0}
    meta = make_meta(params, mass=mass, view=_view(R_E),
                     special_case="SC1", inertial=True,
                     force_model=force_model, force_physical=g_model == "central",
                     conserved=conserved, integration=integration_meta(atol))
    return build_run(t, frame, motion, meta, force=force, scalars=scalars)
