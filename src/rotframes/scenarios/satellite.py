"""Orbiting-frame scenarios: E2 (§8.6), D1 (App. D) and D2 (App. F, reconstructed).

S is inertial and Earth-centred; S' rides with the centre of mass on a circular orbit,
Q = Rx(ωt), b = b0 e'3, Special Case #1 (7.13) (:func:`orbit_frame`).  The tethered pair is
at rest in S', the dumbbell's centre of gravity is computed without cancellation, and its
libration is integrated; geometry and force models: docs/scenarios.md, "Earth and orbiting
frames".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rotframes.display import Display, Line, StoryPlot
from rotframes.errors import ParameterError
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, cross, to_S
from rotframes.rotations import Rx
from rotframes.run import Run
from rotframes.scenarios.base import (
    Param,
    build_run,
    make_meta,
    register,
    stack3,
)
from rotframes.scenarios.ode import integrate, integration_meta

GM_EARTH = 3.986004418e14  # m³/s²
B_ORBIT = 6571e3  # m, 6371 + 200 km (D.3.14)


#: Display hints (``meta["view"]``): the Earth (mean radius) at rest in S, the tether drawn
#: from the centre of mass O' to the marker.
ORBIT_VIEW: dict[str, Any] = {"globe": {"radius": 6.371e6, "frame": "S"}, "string": True}


def orbit_frame(t: Array, omega: float, b0: float) -> FrameMotion:
    """Build the orbit frame Q = Rx(ωt): ω = ω e1, b = b0 e'3 = b0 (0, −sin ωt, cos ωt).

    Special Case #1: ḃ_S = ω×b, b̈_S = −ω² b (7.13).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    omega : float
        Orbital rate ω, rad/s.
    b0 : float
        Orbit radius, m.

    Returns
    -------
    FrameMotion
    """
    n = t.shape[0]
    R = Rx(-omega * t)
    b = b0 * R[:, 2, :]
    w = stack3(omega, 0.0, 0.0, n)
    b_S = cross(w, b)
    # b̈_S = ω×ḃ_S (= −ω² b), formed as in (7.11) so that b̈_S' cancels to exactly 0
    return FrameMotion(R=R, omega=w, omega_dot=np.zeros((n, 3)), b=b, b_S=b_S,
                       b_SS=cross(w, b_S))


def _orbit_period(p: dict[str, Any], key: str = "b0") -> float:
    return 2.0 * math.pi * math.sqrt(p[key] ** 3 / p["GM"])


def _inv_cube_minus_one(b0: float, d: tuple[Any, Any, Any]) -> Any:
    """Compute y = (b0/|b + d|)³ − 1 for b = b0 e'3 without cancellation (S' components)."""
    x = (2.0 * b0 * d[2] + d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / (b0 * b0)
    return np.expm1(-1.5 * np.log1p(x))


# --------------------------------------------------------------------------- E2

TETHER_DISPLAY = Display(
    story=(StoryPlot("tension", "tether tension: exact vs 3mω²Δr (8.6)", "N",
                     (Line("tension", "scalar:tension", 2.5),
                      Line("3 m ω² Δr", "scalar:tension_linear", 1.5)), compare=True),),
    units={"tension": "N", "tension_linear": "N", "f1": "N", "f2": "N", "orbit_rate": "rad/s"},
)
COG_DISPLAY = Display(
    story=(StoryPlot("cog", "centre of gravity beyond the centre of mass: r_cog − b0", "m",
                     (Line("r_cog − b0", "scalar:dr_cog"),)),),
    units={"r_cog": "m", "dr_cog": "m", "delta": "rad", "theta": "rad"},
)
LIBRATION_DISPLAY = Display(
    story=(StoryPlot("libration", "libration angles of the dumbbell", "deg",
                     (Line("pitch (in the orbit plane)", "scalar:pitch"),
                      Line("roll (toward the orbit normal)", "scalar:roll"))),
           StoryPlot("tension", "tether tension", "N", (Line("tension", "scalar:tension"),))),
    units={"theta": "rad", "phi": "rad", "pitch": "rad", "roll": "rad", "tension": "N",
           "jacobi": "J", "cms_accel_defect": "m/s²"},
    conserved=("jacobi",),
)

@register(
    "tethered-pair",
    display=TETHER_DISPLAY,
    params=(
        Param("GM", GM_EARTH, "m³/s²", "G M_E", positive=True),
        Param("r0", B_ORBIT, "m", "orbit radius of the cms (= centre of gravity, 8.6.7)",
              positive=True),
        Param("dr", 5.0, "m", "Δr: each mass sits Δr from the cms (r1,2 = r0 ± Δr)",
              nonnegative=True),
        Param("mass", 100.0, "kg", "mass m of each end (m1 = m2, §8.6)", positive=True),
        Param("particle", "outer", "", "which mass is the logged particle: outer (m1 at r1)"
              " or inner (m2 at r2)", kind="choice", choices=("outer", "inner")),
        Param("omega_model", "exact", "", "exact: ω with f(r1) + f(r2) = 0; point: "
              "ω² = GM/r0³ (8.6.7)", kind="choice", choices=("exact", "point")),
    ),
    section="E2: §8.6",
    summary="two masses tethered at rest in the orbiting frame; tether tension T",
    t_end=lambda p: _orbit_period(p, "r0"),
    steps=501,
)
def tethered_pair(t: Array, *, GM: float, r0: float, dr: float, mass: float, particle: str,
                  omega_model: str) -> Run:
    """Simulate E2: two masses at rest in S' on the radial line.

    v' = a' = 0 at r' = ±Δr e'3; T = f(r1) = −f(r2) (8.6.5), f of (8.6.8).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "tethered-pair").

    Returns
    -------
    Run
    """
    if not dr < r0:
        raise ParameterError("tethered-pair: parameter dr must be < r0")
    n = t.shape[0]
    r1, r2 = r0 + dr, r0 - dr
    if omega_model == "exact":
        omega = math.sqrt(GM * (1.0 / r1 ** 2 + 1.0 / r2 ** 2) / (r1 + r2))
    else:
        omega = math.sqrt(GM / r0 ** 3)  # (8.6.7)

    def f(r: float) -> float:  # gravity + centrifugal, (8.6.8)
        return -mass * GM / r ** 2 + mass * omega * omega * r

    f1, f2 = f(r1), f(r2)
    tension = f1 if particle == "outer" else -f2
    sign = 1.0 if particle == "outer" else -1.0
    ri = r1 if particle == "outer" else r2
    frame = orbit_frame(t, omega, r0)
    zero = np.zeros((n, 3))
    motion = ParticleMotion(to_S(frame.R, stack3(0.0, 0.0, sign * dr, n)), zero, zero)
    rhat = frame.b / r0
    # gravity −m GM/r² r̂ plus the tension, pulling the outer end in and the inner end out
    force = (-mass * GM / ri ** 2 - sign * tension) * rhat
    params = {"GM": GM, "r0": r0, "dr": dr, "mass": mass, "particle": particle,
              "omega_model": omega_model}
    note = ("T = f(r1) = −f(r2) (8.6.5)" if omega_model == "exact" else
            "ω from (8.6.7): f(r1) ≠ −f(r2), so the logged end is balanced by its own "
            "tension (f(r1) outer, −f(r2) inner) and the pair is not exactly rigid")
    meta = make_meta(params, mass=mass, view=ORBIT_VIEW, special_case="SC1", inertial=True,
        force_model=f"F = −m GM r̂/r² ∓ T r̂ (gravity and tether); {note}",
        force_physical=omega_model == "exact",
        conserved={"L_x": "L[0]", "radius": "norm(r)", "speed": "norm(v_S)"},
        omega=omega,
    )
    ones = np.ones(n)
    scalars = {"tension": tension * ones, "f1": f1 * ones, "f2": f2 * ones,
               "tension_linear": 3.0 * mass * omega * omega * dr * ones,
               "orbit_rate": omega * ones}
    return build_run(t, frame, motion, meta, force=force, scalars=scalars)


# --------------------------------------------------------------------------- D1
def cog_offset(b0: float, m1: float, m2: float, d1: tuple[Any, Any, Any]
               ) -> tuple[Any, Any, Any]:
    """Compute (r_cog, r_cog − b0, δ) for masses at b + d1 and b − (m1/m2) d1.

    F = −(GM M/b0³)(b + w), w = Σ μ_i (b + d_i) y_i, y_i = (b0/|b + d_i|)³ − 1 (no
    cancellation: Σ m_i d_i = 0); r_cog = √(GM M/|F|) (D.1.6) = b0 (1 + z)^(−1/4) with
    |b + w|² = b0²(1 + z); tan δ = −F_y/F_z (D.2.18).

    Parameters
    ----------
    b0 : float
        Orbit radius, m.
    m1, m2 : float
        The masses, kg.
    d1 : tuple of 3 float or (N,) float64
        Offset of m1 from the cms, S' components, m.

    Returns
    -------
    r_cog, dr_cog : float or (N,) float64
        Distance of the centre of gravity from the Earth's centre and r_cog − b0, m.
    delta : float or (N,) float64
        δ, rad.
    """
    M = m1 + m2
    q = -m1 / m2
    d2 = (q * d1[0], q * d1[1], q * d1[2])
    y1, y2 = _inv_cube_minus_one(b0, d1), _inv_cube_minus_one(b0, d2)
    mu1, mu2 = m1 / M, m2 / M
    wx = mu1 * d1[0] * y1 + mu2 * d2[0] * y2
    wy = mu1 * d1[1] * y1 + mu2 * d2[1] * y2
    wz = mu1 * (b0 + d1[2]) * y1 + mu2 * (b0 + d2[2]) * y2
    z = (2.0 * b0 * wz + wx * wx + wy * wy + wz * wz) / (b0 * b0)
    dr = b0 * np.expm1(-0.25 * np.log1p(z))
    return b0 + dr, dr, np.arctan2(-wy, b0 + wz)


@register(
    "dumbbell-cog",
    display=COG_DISPLAY,
    params=(
        Param("GM", GM_EARTH, "m³/s²", "G M_E", positive=True),
        Param("b0", B_ORBIT, "m", "orbit radius b of the cms (D.3.14)", positive=True),
        Param("s", 1000.0, "m", "stick length s = r1 + r2 (D.3.16: 10 m, 1 km, 50 km)",
              positive=True),
        Param("mass", 100.0, "kg", "m1, the marker's mass", positive=True),
        Param("m2", 100.0, "kg", "m2, the other mass", positive=True),
        Param("theta0", math.pi / 2, "rad", "polar angle θ of m1 from e'3 toward +e'2 at "
              "t = 0 (π/2: horizontal, the (D.3.16) case)"),
        Param("attitude", "orbit", "", "orbit: θ fixed in S'; inertial: the dumbbell is "
              "fixed in S, θ = θ0 + ωt (D.1.8)", kind="choice",
              choices=("orbit", "inertial")),
    ),
    section="D1: App. D",
    summary="centre of gravity of a dumbbell satellite: r_cog and δ (D.2.18), (D.2.21)",
    t_end=_orbit_period,
    steps=1001,
)
def dumbbell_cog(t: Array, *, GM: float, b0: float, s: float, mass: float, m2: float,
                 theta0: float, attitude: str) -> Run:
    """Simulate D1: the m1 marker at r'1 = r1(0, sinθ, cosθ); r_cog, δ as scalars.

    ω = √(GM/b0³) (D.2); θ = θ0 (``attitude=orbit``) or θ0 + ωt (``attitude=inertial``).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "dumbbell-cog").

    Returns
    -------
    Run
    """
    if not s < b0:
        raise ParameterError("dumbbell-cog: parameter s must be < b0")
    n = t.shape[0]
    m1, M = mass, mass + m2
    omega = math.sqrt(GM / b0 ** 3)
    r1 = s * m2 / M  # m1 r1 = m2 r2 (D.2.8)
    th_d = omega if attitude == "inertial" else 0.0
    th = theta0 + th_d * t
    c, sn = np.cos(th), np.sin(th)
    rp = r1 * stack3(0.0, sn, c, n)
    vp = r1 * th_d * stack3(0.0, c, -sn, n)
    ap = -r1 * th_d * th_d * stack3(0.0, sn, c, n)
    frame = orbit_frame(t, omega, b0)
    R = frame.R
    motion = ParticleMotion(to_S(R, rp), to_S(R, vp), to_S(R, ap))
    r_cog, dr_cog, delta = cog_offset(b0, m1, m2, (rp[:, 0], rp[:, 1], rp[:, 2]))
    params = {"GM": GM, "b0": b0, "s": s, "mass": mass, "m2": m2, "theta0": theta0,
              "attitude": attitude}
    conserved = {"marker_radius": "norm(rp)", "x_normal": "Sp_rp[0]"}
    if attitude == "orbit":
        conserved.update({"r_cog": "r_cog", "delta": "delta"})
    meta = make_meta(params, mass=mass, view=ORBIT_VIEW, special_case="SC1", inertial=True,
        force_model="none logged: prescribed kinematics (App. D is statics)",
        conserved=conserved, omega=omega, r1=r1, r2=s - r1,
    )
    scalars = {"r_cog": r_cog, "dr_cog": dr_cog, "delta": delta, "theta": th}
    return build_run(t, frame, motion, meta, scalars=scalars)


# --------------------------------------------------------------------------- D2
def libration_accel(GM: float, b0: float, m1: float, m2: float, omega: float, y: Any
                    ) -> tuple[Any, Any, Any, Any]:
    """Compute ρ̈ of the rigid dumbbell in S' components (App. F [RECON]) and λ = T/(μ|ρ|).

    G1 − G2 = −(GM/b0³)[ρ + b(y1 − y2) + d1 y1 − d2 y2] (d1 = (m2/M)ρ, d2 = −(m1/M)ρ,
    y_i of :func:`_inv_cube_minus_one`); A = G1 − G2 − ω×(ω×ρ) − 2ω×ρ̇ with ω = ω e'1;
    ρ̈ = A − λρ, λ = (ρ·A + |ρ̇|²)/|ρ|² from d²|ρ|²/dt² = 0.

    Parameters
    ----------
    GM : float
        m³/s².
    b0 : float
        Orbit radius, m.
    m1, m2 : float
        The masses, kg.
    omega : float
        Orbital rate, rad/s.
    y : (6,) or (6, N) float64
        (ρ, ρ̇), S' components, m and m/s.

    Returns
    -------
    ax, ay, az : float or (N,) float64
        ρ̈, m/s².
    lam : float or (N,) float64
        λ, 1/s².
    """
    M = m1 + m2
    k = GM / b0 ** 3
    x, yy, z, vx, vy, vz = y[0], y[1], y[2], y[3], y[4], y[5]
    d1 = (m2 / M * x, m2 / M * yy, m2 / M * z)
    d2 = (-m1 / M * x, -m1 / M * yy, -m1 / M * z)
    y1, y2 = _inv_cube_minus_one(b0, d1), _inv_cube_minus_one(b0, d2)
    gx = -k * (x + d1[0] * y1 - d2[0] * y2)
    gy = -k * (yy + d1[1] * y1 - d2[1] * y2)
    gz = -k * (z + b0 * (y1 - y2) + d1[2] * y1 - d2[2] * y2)
    # −ω×(ω×ρ) = ω²(0, y, z); −2ω×ρ̇ = 2ω(0, ż, −ẏ) for ω = ω e'1
    w2 = omega * omega
    ax, ay, az = gx, gy + w2 * yy + 2.0 * omega * vz, gz + w2 * z - 2.0 * omega * vy
    lam = (x * ax + yy * ay + z * az + vx * vx + vy * vy + vz * vz) / (x * x + yy * yy + z * z)
    return ax - lam * x, ay - lam * yy, az - lam * z, lam


def libration_rhs(GM: float, b0: float, m1: float, m2: float, omega: float):
    """Build the right-hand side (ρ, ρ̇) -> (ρ̇, ρ̈) of :func:`libration_accel`."""

    def rhs(_t: float, y: Array) -> Array:
        ax, ay, az, _ = libration_accel(GM, b0, m1, m2, omega, y)
        return np.array([y[3], y[4], y[5], ax, ay, az])

    return rhs


@register(
    "dumbbell-satellite",
    display=LIBRATION_DISPLAY,
    params=(
        Param("GM", GM_EARTH, "m³/s²", "G M_E", positive=True),
        Param("b0", B_ORBIT, "m", "orbit radius of the cms", positive=True),
        Param("s", 1000.0, "m", "stick length s", positive=True),
        Param("mass", 100.0, "kg", "m1, the marker's mass", positive=True),
        Param("m2", 100.0, "kg", "m2, the other mass", positive=True),
        Param("mode", "in-plane", "", "in-plane: pitch in the orbit plane (√3 ω); "
              "out-of-plane: roll toward the orbit normal (2ω)", kind="choice",
              choices=("in-plane", "out-of-plane")),
        Param("theta0", 0.05, "rad", "initial tilt of ρ from the radial e'3"),
        Param("theta_dot0", 0.0, "rad/s", "initial tilt rate in the mode's plane"),
    ),
    section="D2: App. F [RECON], (F.3.13), §8.6",
    summary="dumbbell (tethered) satellite libration in the orbit frame",
    t_end=lambda p: 2.0 * _orbit_period(p),
    steps=1001,
)
def dumbbell_satellite(t: Array, *, GM: float, b0: float, s: float, mass: float, m2: float,
                       mode: str, theta0: float, theta_dot0: float) -> Run:
    """Simulate D2: ρ integrated with exact gravity and the stick tension; the marker is m1.

    The cms is assumed on the Kepler circle (D.2); the Jacobi integral is conserved.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "dumbbell-satellite").

    Returns
    -------
    Run
    """
    if not s < b0:
        raise ParameterError("dumbbell-satellite: parameter s must be < b0")
    n = t.shape[0]
    m1, M = mass, mass + m2
    mu = m1 * m2 / M
    omega = math.sqrt(GM / b0 ** 3)
    c, sn = math.cos(theta0), math.sin(theta0)
    if mode == "in-plane":
        y0 = [0.0, s * sn, s * c, 0.0, s * theta_dot0 * c, -s * theta_dot0 * sn]
    else:
        y0 = [s * sn, 0.0, s * c, s * theta_dot0 * c, 0.0, -s * theta_dot0 * sn]
    rhs = libration_rhs(GM, b0, m1, m2, omega)
    atol = np.array([s] * 3 + [s * omega] * 3) * 1e-13
    Y = integrate(rhs, np.array(y0), t, atol=atol)
    ax, ay, az, lam = libration_accel(GM, b0, m1, m2, omega, Y)
    rho, rho_d, rho_dd = Y[0:3].T, Y[3:6].T, np.stack([ax, ay, az], axis=1)
    frame = orbit_frame(t, omega, b0)
    R = frame.R
    q = m2 / M
    motion = ParticleMotion(to_S(R, q * rho), to_S(R, q * rho_d), to_S(R, q * rho_dd))
    rr = np.einsum("ni,ni->n", rho, rho)
    tension = mu * lam * np.sqrt(rr)
    d1 = q * rho
    d2 = -(m1 / M) * rho
    k = GM / b0 ** 3
    y1 = _inv_cube_minus_one(b0, (d1[:, 0], d1[:, 1], d1[:, 2]))
    y2 = _inv_cube_minus_one(b0, (d2[:, 0], d2[:, 1], d2[:, 2]))
    bvec = stack3(0.0, 0.0, b0, n)
    u1, u2 = bvec + d1, bvec + d2
    g1 = -k * u1 * (1.0 + y1)[:, None]
    defect = -k * (m1 * u1 * y1[:, None] + m2 * u2 * y2[:, None]) / M  # Ā − b̈_S
    force_Sp = m1 * g1 - (mu * lam)[:, None] * rho - m1 * defect
    params = {"GM": GM, "b0": b0, "s": s, "mass": mass, "m2": m2, "mode": mode,
              "theta0": theta0, "theta_dot0": theta_dot0}
    jacobi_expr = ("0.5*m*(m+m2)/m2*(dot(vp_Sp,vp_Sp) - dot(cross(omega,rp),cross(omega,rp)))"
                   " - GM*m/norm(r) - GM*m2/norm(b - (m/m2)*rp)")
    meta = make_meta(params, mass=mass, view=ORBIT_VIEW, special_case="SC1", inertial=True,
        force_model="F = m1 g1 − T ρ̂ − m1 (Ā − b̈_S): gravity on m1 and the stick tension, "
                    "less m1 times the defect between the pair's true mean gravitational "
                    "acceleration Ā and the prescribed Kepler-circle b̈_S (D.2 assumption)",
        force_physical=False,
        conserved={"jacobi": jacobi_expr, "marker_radius": "norm(rp)"},
        integration=integration_meta(atol), omega=omega,
    )
    wr = cross(np.broadcast_to(np.array([omega, 0.0, 0.0]), (n, 3)), rho)
    r1n = np.linalg.norm(u1, axis=1)
    r2n = np.linalg.norm(u2, axis=1)
    jacobi = (0.5 * mu * (np.einsum("ni,ni->n", rho_d, rho_d) - np.einsum("ni,ni->n", wr, wr))
              - GM * m1 / r1n - GM * m2 / r2n)
    rn = np.sqrt(rr)
    scalars = {"theta": np.arccos(np.clip(rho[:, 2] / rn, -1.0, 1.0)),
               "phi": np.arctan2(rho[:, 1], rho[:, 0]),
               "pitch": np.arctan2(rho[:, 1], rho[:, 2]),
               "roll": np.arctan2(rho[:, 0], rho[:, 2]),
               "tension": tension, "jacobi": jacobi,
               "cms_accel_defect": np.linalg.norm(defect, axis=1)}
    return build_run(t, frame, motion, meta, force=to_S(R, force_Sp), scalars=scalars)

