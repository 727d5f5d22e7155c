"""The pendulum scenarios P1-P3 (App. C): simple, spherical and Foucault pendulum.

The pivot is the S' origin, the lab axes north, east, down (NED), gravity +g e'3, θ from
straight down.  P1 is the exact elliptic solution (C.4.26), P2 and P3 integrate (C.6.6) with
the tension from the constraint.  Geometry, parameters and the force model of ``foucault``
(which F is logged and when it is physical) are in docs/scenarios.md, "Pendulums".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.special import ellipj, ellipk

from rotframes.display import Display, Line, StoryPlot, TopSpec
from rotframes.errors import ParameterError
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, cross, to_S
from rotframes.rotations import Rz
from rotframes.run import Run
from rotframes.scenarios.base import (
    Param,
    build_run,
    make_meta,
    register,
    stack3,
)
from rotframes.scenarios.earth import SIDEREAL_OMEGA, _cross_c, earth_frame, omega_Sp
from rotframes.scenarios.ode import integrate, integration_meta

#: Display hints (``meta["view"]``): the lab is NED (z down), the bob hangs on a string.
LAB_VIEW: dict[str, Any] = {"coordinates": {"S": "NED", "Sp": "NED"}, "string": True}


def _foucault_view(R_E: float) -> dict[str, Any]:
    """Foucault's lab: NED in S', S Earth-centred (z up, the polar axis), the Earth turning
    with the lab (none on the platform, where R_E = 0)."""
    if R_E <= 0:  # the platform: S is the inertial lab, NED as well
        return LAB_VIEW
    return {"coordinates": {"S": "z-up", "Sp": "NED"}, "string": True,
            "globe": {"radius": R_E, "frame": "Sp"}}


def still_frame(n: int) -> FrameMotion:
    """Build a frame with ω = 0 and b = 0: S' coincides with S (R = I).

    Parameters
    ----------
    n : int
        Number of samples N.

    Returns
    -------
    FrameMotion
    """
    zero = np.zeros((n, 3))
    return FrameMotion(R=np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), omega=zero,
                       omega_dot=zero, b=zero, b_S=zero, b_SS=zero)


def pendulum_rhs(g: float, w: tuple[float, float, float], centrifugal: bool):
    """Build the right-hand side of (C.6.6) in S' components, state (x, y, z, ẋ, ẏ, ż).

    a' = g e'3 + A_ω − λ r', λ = T/(m|r'|) from d²|r'|²/dt² = 0:
    λ = (r'·(g e'3 + A_ω) + |v'|²)/|r'|², A_ω = −2ω×v' [− ω×(ω×r')].

    Parameters
    ----------
    g : float
        Uniform gravity, m/s².
    w : tuple of 3 float
        (ω)', rad/s.
    centrifugal : bool
        Add −ω×(ω×r').

    Returns
    -------
    callable
        ``rhs(t, y) -> y'``, y of shape (6,) or (6, N) (written component-wise), m and m/s.
    """

    def rhs(_t: float, y: Array) -> Array:
        x, yy, z, vx, vy, vz = y[0], y[1], y[2], y[3], y[4], y[5]
        cx, cy, cz = _cross_c(w, (vx, vy, vz))
        fx, fy, fz = -2.0 * cx, -2.0 * cy, g - 2.0 * cz
        if centrifugal:
            wr = _cross_c(w, (x, yy, z))
            wwr = _cross_c(w, wr)
            fx, fy, fz = fx - wwr[0], fy - wwr[1], fz - wwr[2]
        lam = (x * fx + yy * fy + z * fz + vx * vx + vy * vy + vz * vz) / (
            x * x + yy * yy + z * z)
        return np.array([vx, vy, vz, fx - lam * x, fy - lam * yy, fz - lam * z])

    return rhs


def _angles(r: Array) -> dict[str, Array]:
    rn = np.linalg.norm(r, axis=1)
    return {"theta": np.arccos(np.clip(r[:, 2] / rn, -1.0, 1.0)),
            "azimuth": np.arctan2(r[:, 1], r[:, 0])}


# --------------------------------------------------------------------------- P1
def _simple_period(p: dict[str, Any]) -> float:
    k = math.sin(math.radians(p["theta0_deg"]) / 2.0)
    return 4.0 * float(ellipk(k * k)) / math.sqrt(p["g"] / p["l"])



SIMPLE_DISPLAY = Display(
    story=(StoryPlot("swing", "swing angle θ from straight down", "deg",
                     (Line("θ", "scalar:theta"),)),
           StoryPlot("tension", "string tension T", "N", (Line("T", "scalar:tension"),))),
    units={"theta": "rad", "theta_dot": "rad/s", "tension": "N", "energy": "J"},
    conserved=("energy",),
)
SPHERICAL_DISPLAY = Display(
    story=(StoryPlot("polar", "polar angle θ of the bob from straight down", "deg",
                     (Line("θ", "scalar:theta"),)),
           StoryPlot("azimuth", "azimuth φ of the bob (unwrapped)", "deg",
                     (Line("φ", "scalar:azimuth"),))),
    tops=(TopSpec("Sp", "Sp:rp", "the bob seen from above (N up)", (1.0, 0.0, 0.0)),),
    units={"theta": "rad", "azimuth": "rad", "phi_dot": "rad/s", "tension": "N",
           "energy": "J"},
    angles={"azimuth": "azimuth"},
    conserved=("energy",),
)
FOUCAULT_DISPLAY = Display(
    story=(StoryPlot("swing_plane", "swing-plane azimuth vs ω sin(latitude) t", "deg",
                     (Line("azimuth of the swing plane (N→E)", "swing_plane", 2.5),
                      Line("ψ0 + ω sin(latitude) t", "rate:foucault_rate", 1.5)),
                     compare=True),),
    tops=(TopSpec("Sp", "Sp:rp", "Foucault rosette: the bob seen from above in the lab (N up)",
                  (1.0, 0.0, 0.0)),),
    units={"theta": "rad", "azimuth": "rad", "tension": "N", "energy": "J"},
    angles={"azimuth": "axial"},
    conserved=("energy",),
)

@register(
    "simple-pendulum",
    display=SIMPLE_DISPLAY,
    params=(
        Param("theta0_deg", 90.0, "deg", "amplitude θ0 (0 <= θ0 < 180°)", nonnegative=True,
              bounds=(0.0, 180.0)),
        Param("start", "rest", "", "rest: θ(0) = θ0, θ̇(0) = 0 (C.4.26); bottom: θ(0) = 0, "
              "θ̇(0) = 2Ω sin(θ0/2) (C.4.20)", kind="choice", choices=("rest", "bottom")),
        Param("l", 1.0, "m", "length l", positive=True),
        Param("g", 1.0, "m/s²", "gravity g (Ω = √(g/l) = 1 as in (C.4.22))", positive=True),
        Param("phi0", 0.0, "rad", "azimuth φ of the swing plane from e'1"),
        Param("mass", 1.0, "kg", "bob mass m", positive=True),
    ),
    section="P1: App. C.4",
    summary="simple pendulum, exact elliptic-function solution (C.4.20), (C.4.26)",
    t_end=lambda p: 2.0 * _simple_period(p) if p["theta0_deg"] > 0 else 10.0,
)
def simple_pendulum(t: Array, *, theta0_deg: float, start: str, l: float, g: float,
                    phi0: float, mass: float) -> Run:
    """Simulate P1: the exact elliptic solution.

    θ = 2 arcsin[k sn(u, k)], u = Ωt (+K) (C.4.20, C.4.26); m = k² for scipy (C.4.28).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "simple-pendulum").

    Returns
    -------
    Run
    """
    if not theta0_deg < 180.0:
        raise ParameterError(f"simple-pendulum: parameter theta0_deg = {theta0_deg!r} must "
                             "be < 180 (the period diverges at 180°)")
    n = t.shape[0]
    Om = math.sqrt(g / l)
    k = math.sin(math.radians(theta0_deg) / 2.0)
    K = float(ellipk(k * k))
    u = Om * t + (K if start == "rest" else 0.0)
    sn, cn, _dn, _ = ellipj(u, k * k)
    theta = 2.0 * np.arcsin(k * sn)
    theta_d = 2.0 * k * Om * cn
    c, s = np.cos(theta), np.sin(theta)
    theta_dd = -(g / l) * s  # the EOM (C.4.2); = −2kΩ² sn dn
    cp, sp = math.cos(phi0), math.sin(phi0)
    rhat = stack3(s * cp, s * sp, c, n)
    that = stack3(c * cp, c * sp, -s, n)
    r = l * rhat
    v = (l * theta_d)[:, None] * that
    a = (l * theta_dd)[:, None] * that - (l * theta_d * theta_d)[:, None] * rhat
    tension = mass * l * theta_d ** 2 + mass * g * c  # T/(ml) = θ̇² + (g/l) cosθ (C.4.2)
    force = mass * g * stack3(0.0, 0.0, 1.0, n) - tension[:, None] * rhat
    params = {"theta0_deg": theta0_deg, "start": start, "l": l, "g": g, "phi0": phi0,
              "mass": mass}
    meta = make_meta(params, mass=mass, view=LAB_VIEW, special_case="SC1+SC2",
        inertial=True,
        force_model="F = m g e3 − T r̂ (gravity along +e3 = down, string tension)",
        force_physical=True,
        conserved={"energy": "0.5*m*dot(v_S,v_S) + m*g*(l - r[2])", "rod": "norm(r)"},
        period=4.0 * K / Om, k=k,
        # the closed form's time argument is u/Ω = t + K/Ω (start=rest): its rounding is
        # ε |t − time_origin|, which the derivative check allows for (θ̇ near the first
        # turning point is otherwise wrong by ε K against its small size)
        time_origin=-K / Om if start == "rest" else 0.0,
    )
    energy = 0.5 * mass * (l * theta_d) ** 2 + mass * g * l * (1.0 - c)  # zero at the bottom
    scalars = {"theta": theta, "theta_dot": theta_d, "tension": tension, "energy": energy}
    return build_run(t, still_frame(n), ParticleMotion(r, v, a), meta, force=force,
                     scalars=scalars)


# --------------------------------------------------------------------------- P2
@register(
    "spherical-pendulum",
    display=SPHERICAL_DISPLAY,
    params=(
        Param("mode", "free", "", "free: the given initial rates; conical: θ̇ = 0 and "
              "φ̇² = (g/l)/cosθ0 (C.5.20)", kind="choice", choices=("free", "conical")),
        Param("theta0", 0.5, "rad", "initial polar angle θ(0) from straight down"),
        Param("phi0", 0.0, "rad", "initial azimuth φ(0) from e'1"),
        Param("theta_dot0", 1.7, "rad/s", "initial θ̇ (C.5.39)"),
        Param("phi_dot0", 1.0, "rad/s", "initial φ̇ (C.5.39; ignored when mode=conical)"),
        Param("l", 1.0, "m", "length l", positive=True),
        Param("g", 1.0, "m/s²", "gravity g (g/l = 1 reproduces the (C.5.39) trajectory)",
              positive=True),
        Param("mass", 1.0, "kg", "bob mass m", positive=True),
    ),
    section="P2: App. C.5",
    summary="spherical pendulum (conical, thin ellipse/Airy, kicked orbit (C.5.39))",
    t_end=12.0,
    steps=2001,
)
def spherical_pendulum(t: Array, *, mode: str, theta0: float, phi0: float,
                       theta_dot0: float, phi_dot0: float, l: float, g: float,
                       mass: float) -> Run:
    """Simulate P2: (C.5.1) integrated in Cartesian form; L_z (C.5.4-6) and E (C.5.9) conserved.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "spherical-pendulum").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    if mode == "conical":
        if not math.cos(theta0) > 0:
            raise ParameterError("spherical-pendulum: mode=conical needs cos(theta0) > 0")
        theta_dot0, phi_dot0 = 0.0, math.sqrt(g / l / math.cos(theta0))  # (C.5.20)
    ct, st, cp, sp = math.cos(theta0), math.sin(theta0), math.cos(phi0), math.sin(phi0)
    r0 = l * np.array([st * cp, st * sp, ct])
    v0 = l * (theta_dot0 * np.array([ct * cp, ct * sp, -st])
              + st * phi_dot0 * np.array([-sp, cp, 0.0]))
    rhs = pendulum_rhs(g, (0.0, 0.0, 0.0), False)
    vscale = math.sqrt(g * l) + l * (abs(theta_dot0) + abs(phi_dot0))
    atol = np.array([l] * 3 + [vscale] * 3) * 1e-13
    Y = integrate(rhs, np.concatenate([r0, v0]), t, atol=atol)
    A = rhs(0.0, Y)
    r, v, a = Y[0:3].T, Y[3:6].T, A[3:6].T
    lam = (g * r[:, 2] + np.einsum("ni,ni->n", v, v)) / np.einsum("ni,ni->n", r, r)
    tension = mass * lam * np.linalg.norm(r, axis=1)
    force = mass * g * stack3(0.0, 0.0, 1.0, n) - (mass * lam)[:, None] * r
    rho2 = r[:, 0] ** 2 + r[:, 1] ** 2
    phi_dot = (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0]) / np.where(rho2 > 0, rho2, 1.0)
    params = {"mode": mode, "theta0": theta0, "phi0": phi0, "theta_dot0": theta_dot0,
              "phi_dot0": phi_dot0, "l": l, "g": g, "mass": mass}
    meta = make_meta(params, mass=mass, view=LAB_VIEW, special_case="SC1+SC2",
        inertial=True,
        force_model="F = m g e3 − T r̂ (gravity along +e3 = down; T < 0 means the rod "
                    "pushes, as in (C.5.39))",
        force_physical=True,
        conserved={"energy": "0.5*m*dot(v_S,v_S) - m*g*r[2]", "L_z": "L[2]",
                   "rod": "norm(r)"},
        integration=integration_meta(atol),
    )
    scalars = {**_angles(r), "phi_dot": phi_dot, "tension": tension,
               "energy": 0.5 * mass * np.einsum("ni,ni->n", v, v) - mass * g * r[:, 2]}
    return build_run(t, still_frame(n), ParticleMotion(r, v, a), meta, force=force,
                     scalars=scalars)


# --------------------------------------------------------------------------- P3
def platform_frame(t: Array, omega: float) -> FrameMotion:
    """Build the rotating platform at the pole: ω = −ω e3 (up, NED), b = 0, R = Rz(ωt).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    omega : float
        Platform rate, rad/s.

    Returns
    -------
    FrameMotion
    """
    n = t.shape[0]
    zero = np.zeros((n, 3))
    return FrameMotion(R=Rz(omega * t), omega=stack3(0.0, 0.0, -omega, n),
                       omega_dot=zero, b=zero, b_S=zero, b_SS=zero)


@register(
    "foucault",
    display=FOUCAULT_DISPLAY,
    params=(
        Param("latitude_deg", 48.8468, "deg", "latitude of the pivot (Pantheon, C.5.35)",
              bounds=(-90.0, 90.0)),
        Param("omega_E", SIDEREAL_OMEGA, "rad/s", "Earth's rate, sidereal day 23.9344699 h "
              "(C.5.35)"),
        Param("l", 67.0, "m", "string length l (C.5.35)", positive=True),
        Param("g", 9.81, "m/s²", "uniform effective gravity g (C.5.35)", positive=True),
        Param("mass", 28.0, "kg", "bob mass m (C.5.35)", positive=True),
        Param("x0", 1.0, "m", "initial displacement along e'1 (north) (C.8.6)"),
        Param("vy0", 0.0, "m/s", "initial velocity along e'2 (east), S' components "
              "(C.8.11-13: 0, ±0.1)"),
        Param("R_E", 6.37e6, "m", "distance of the pivot from Earth's centre, |b|",
              nonnegative=True),
        Param("lambda0", 0.0, "rad", "longitude of the pivot at t = 0"),
        Param("platform", False, "", "rotating platform instead of Earth (C.8.11-13): "
              "β = 0, b = 0, ω = 2π/platform_period", kind="bool"),
        Param("platform_period", 77.0, "s", "platform turn period (C.8.11)", positive=True),
        Param("include_rprime_centrifugal", False, "", "add −ω×(ω×r') to (C.6.6) (the "
              "document omits it)", kind="bool"),
    ),
    section="P3: App. C.3, C.5–C.8",
    summary="Foucault pendulum in the NED lab (Pantheon) or on a rotating platform",
    # two hours at the Pantheon: the swing plane turns ω sin(latitude) t = 22.6°, the rosette
    # a fan of 438 swings (C.5.33); the platform runs last 90.3 s (C.8.11-13)
    t_end=lambda p: 90.3 if p["platform"] else 7200.0,
    steps=7201,
)
def foucault(t: Array, *, latitude_deg: float, omega_E: float, l: float, g: float,
             mass: float, x0: float, vy0: float, R_E: float, lambda0: float,
             platform: bool, platform_period: float,
             include_rprime_centrifugal: bool) -> Run:
    """Simulate P3: (C.6.6) integrated in the NED lab, the tension from the constraint.

    On Earth ω' = ω(sinβ, 0, −cosβ) (C.6.2), b = R_E û; on the platform b = 0.  The uniform g
    absorbs the frame's centrifugal term (C.3.5), so the logged F is the force the integrated
    model implies and m a' = F + ΣF_fict (8.1.8) holds as integrated (``meta["force_physical"]``).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "foucault").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    if not abs(x0) < l:
        raise ParameterError(f"foucault: parameter x0 = {x0!r} must satisfy |x0| < l")
    if platform:
        omega = 2.0 * math.pi / platform_period
        latitude_deg, R_E = 90.0, 0.0
        frame = platform_frame(t, omega)
    else:
        omega = omega_E
        frame = earth_frame(t, omega, math.radians(latitude_deg), lambda0, R_E, "NED")
    w_c = omega_Sp(omega, math.radians(latitude_deg), "NED")
    rhs = pendulum_rhs(g, w_c, include_rprime_centrifugal)
    y0 = np.array([x0, 0.0, math.sqrt(l * l - x0 * x0), 0.0, vy0, 0.0])
    vscale = math.sqrt(g * l) * max(abs(x0), 1e-3) / l + abs(vy0)
    atol = np.array([l] * 3 + [vscale] * 3) * 1e-13
    Y = integrate(rhs, y0, t, atol=atol)
    A = rhs(0.0, Y)
    R = frame.R
    rp_Sp, vp_Sp = Y[0:3].T, Y[3:6].T
    motion = ParticleMotion(to_S(R, rp_Sp), to_S(R, vp_Sp), to_S(R, A[3:6].T))
    g_Sp = stack3(0.0, 0.0, g, n)
    # λ = T/(m|r'|): a' = g e'3 + A_ω − λ r'  =>  λ r' = g e'3 + A_ω − a'
    w_Sp = np.broadcast_to(np.array(w_c), (n, 3))
    A_w = -2.0 * cross(w_Sp, vp_Sp)
    if include_rprime_centrifugal:
        A_w = A_w - cross(w_Sp, cross(w_Sp, rp_Sp))
    lam = (np.einsum("ni,ni->n", rp_Sp, g_Sp + A_w) + np.einsum("ni,ni->n", vp_Sp, vp_Sp)) \
        / np.einsum("ni,ni->n", rp_Sp, rp_Sp)
    tension_vec = to_S(R, -(mass * lam)[:, None] * rp_Sp)
    w, rp = frame.omega, motion.x
    force = tension_vec + mass * to_S(R, g_Sp) + mass * cross(w, cross(w, frame.b))
    if not include_rprime_centrifugal:
        force = force + mass * cross(w, cross(w, rp))
    energy_expr = "0.5*m*dot(vp_Sp,vp_Sp) - m*g*Sp_rp[2]"
    if include_rprime_centrifugal:
        energy_expr += " - 0.5*m*dot(cross(omega,rp),cross(omega,rp))"
    conserved = {"energy": energy_expr, "rod": "norm(rp)"}
    if platform:
        conserved["axial"] = "dot(Lp,omega) + m*dot(cross(omega,rp),cross(omega,rp))"
    terms = "tension + m g e'3"
    if not platform:
        terms += " + m ω×(ω×b)"
    if not include_rprime_centrifugal:
        terms += " + m ω×(ω×r')"
    force_model = (f"F = {terms}: the force the integrated model (C.6.6) implies, "
                   "a' = g e'3 − (T/ml) r' − 2ω×v'"
                   + (" − ω×(ω×r')" if include_rprime_centrifugal else "")
                   + (" (uniform g absorbs the frame centrifugal term, C.3.5)"
                      if not platform else ""))
    params = {"latitude_deg": latitude_deg, "omega_E": omega, "l": l, "g": g, "mass": mass,
              "x0": x0, "vy0": vy0, "R_E": R_E, "lambda0": lambda0, "platform": platform,
              "platform_period": platform_period,
              "include_rprime_centrifugal": include_rprime_centrifugal}
    meta = make_meta(params, mass=mass, view=_foucault_view(R_E),
        special_case="SC1+SC2" if platform else "SC1",
        inertial=True, force_model=force_model,
        force_physical=bool(platform and include_rprime_centrifugal),
        conserved=conserved, integration=integration_meta(atol),
        foucault_rate=omega * math.sin(math.radians(latitude_deg)),
        param_note=("platform=true: params hold the effective values, omega_E = "
                    "2π/platform_period, latitude_deg = 90 (β = 0), R_E = 0 (b = 0)")
        if platform else "",
        swing_period=2.0 * math.pi * math.sqrt(l / g),
    )
    tension = mass * lam * np.linalg.norm(rp_Sp, axis=1)
    energy = (0.5 * mass * np.einsum("ni,ni->n", vp_Sp, vp_Sp) - mass * g * rp_Sp[:, 2])
    if include_rprime_centrifugal:
        wr = cross(w_Sp, rp_Sp)
        energy = energy - 0.5 * mass * np.einsum("ni,ni->n", wr, wr)
    scalars = {**_angles(rp_Sp), "tension": tension, "energy": energy}
    return build_run(t, frame, motion, meta, force=force, scalars=scalars)
