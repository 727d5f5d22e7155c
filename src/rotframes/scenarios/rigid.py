"""Rigid bodies R1-R6 (App. I): S inertial, S' the principal body frame, common origin.

b = 0 (Special Cases #1 and #2 at once); the "particle" is a marker fixed in the body, and L
is the body's ``I ω``, ``(L)'_i = I'_i (ω)'_i`` (I.2).  Closed forms use exact derivatives;
integrated motions solve Euler's equations (I.2.6) in S' components (I.4.4) with the attitude
quaternion (DOP853), ω̇ the right-hand side at the samples, never a finite difference.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotframes.display import Display, Line, StoryPlot, TopSpec
from rotframes.errors import ParameterError
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, cross, to_S, to_Sp
from rotframes.rotations import (
    Q_entries,
    Q_from_quat,
    R_from_rotvec,
    Rz,
    euler_zxz_from_R,
    quat_from_euler_zxz,
)
from rotframes.run import Run
from rotframes.scenarios.base import (
    Param,
    build_run,
    make_meta,
    register,
    stack3,
)
from rotframes.scenarios.euler import euler_frame, euler_omega_Sp
from rotframes.scenarios.ode import RTOL, dop853

ATOL = 1e-12

@dataclass(frozen=True)
class FieldTorque:
    """The torque on an axisymmetric body in a field along a unit direction u(t) fixed in S.

    ``N = (g0 + g1 c)(u × e'3)`` with ``c = u·e'3``, i.e. in S' components
    ``N' = (g0 + g1 u'_3)(u'_2, −u'_1, 0)``.  Heavy top (R3): u = ẑ, g0 = M g r_cms
    (N = r_cms e'3 × (−M g ẑ)); dipole (R5): u = Ê, g0 = −q d E (N = p × E); oblate Earth
    (R4, (I.8.7)): u = R̂_sun(t), g1 = 3n²(C − A).

    Attributes
    ----------
    direction : callable
        ``direction(t) -> (u_x, u_y, u_z)``, S components (floats or (N,) arrays).
    g0, g1 : float
        The coefficients, N m.
    """

    direction: Callable[[Any], tuple[Any, Any, Any]]
    g0: float = 0.0
    g1: float = 0.0

    def __call__(self, t: Any, Q: tuple[tuple[Any, Any, Any], ...]) -> tuple[Any, Any, Any]:
        u = self.direction(t)
        # (u)'_i = R_ij u_j = Q_ji u_j (R = Qᵀ)
        up = [Q[0][i] * u[0] + Q[1][i] * u[1] + Q[2][i] * u[2] for i in range(3)]
        G = self.g0 + self.g1 * up[2]
        return G * up[1], -G * up[0], 0.0 * up[0]


def _rates(t: Any, y: tuple[Any, ...], I: tuple[float, float, float],
           torque: FieldTorque | None) -> tuple[Any, ...]:
    """Compute d/dt of (q, ω'): ``q̇ = ½ q ⊗ (0, ω')`` (Q̇ = Q[ω']×) and Euler's equations.

    ``I'_i ω̇'_i = N'_i + ((Iω)' × ω')_i`` (I.4.4); an axis with I'_i = 0 (the dumbbell's rod)
    carries no spin, ω̇'_i = 0.
    """
    w, x, yq, z, w1, w2, w3 = y
    q_dot = (0.5 * (-x * w1 - yq * w2 - z * w3), 0.5 * (w * w1 + yq * w3 - z * w2),
             0.5 * (w * w2 - x * w3 + z * w1), 0.5 * (w * w3 + x * w2 - yq * w1))
    N = (0.0, 0.0, 0.0) if torque is None else torque(t, Q_entries(w, x, yq, z))
    L1, L2, L3 = I[0] * w1, I[1] * w2, I[2] * w3
    rhs = (N[0] + L2 * w3 - L3 * w2, N[1] + L3 * w1 - L1 * w3, N[2] + L1 * w2 - L2 * w1)
    w_dot = tuple(r / Ii if Ii > 0 else 0.0 * r for r, Ii in zip(rhs, I, strict=True))
    return q_dot + w_dot


def integrate_body(t: Array, I: Array, q0: Array, omega0_Sp: Array,
                   torque: FieldTorque | None, rtol: float = RTOL, atol: float = ATOL
                   ) -> tuple[Array, Array, Array, dict[str, Any]]:
    """Integrate Euler's equations (I.4.4) and ``q̇ = ½ q ⊗ (0, ω')`` with DOP853.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    I : (3,) float64
        Principal moments I'_1, I'_2, I'_3, kg m².
    q0 : (4,) float64
        Initial attitude quaternion of Q (w, x, y, z), normalised here.
    omega0_Sp : (3,) float64
        (ω)'(0), rad/s.
    torque : FieldTorque or None
        The external torque, or none.
    rtol, atol : float
        Integrator tolerances.

    Returns
    -------
    R : (N, 3, 3) float64
        Qᵀ from the normalised quaternion.
    omega_Sp, omega_dot_Sp : (N, 3) float64
        (ω)' (rad/s) from the dense output and (ω̇)' (rad/s²) from the right-hand side there.
    integration : dict
        The metadata entry (method, rtol, atol, steps, nfev).

    Raises
    ------
    ScenarioError
        The integration fails or takes too long (:func:`~rotframes.scenarios.ode.dop853`).
    """
    Ii = tuple(float(v) for v in I)

    def rhs(time: float, y: Array) -> list[float]:
        return list(_rates(time, tuple(y.tolist()), Ii, torque))

    y0 = np.concatenate([q0 / np.linalg.norm(q0), omega0_Sp]).astype(np.float64)
    sol = dop853(rhs, y0, (float(t[0]), float(t[-1])), rtol=rtol, atol=atol)
    y = sol.sol(t)
    q = y[:4] / np.linalg.norm(y[:4], axis=0)
    omega_Sp = np.ascontiguousarray(y[4:].T)
    rates = _rates(t, tuple(q) + tuple(y[4:]), Ii, torque)
    omega_dot_Sp = np.stack([np.broadcast_to(r, t.shape) for r in rates[4:]], axis=-1)
    R = np.transpose(Q_from_quat(q.T), (0, 2, 1))
    info = {"method": "DOP853", "rtol": rtol, "atol": atol, "steps": int(sol.t.size - 1),
            "nfev": int(sol.nfev)}
    return R, omega_Sp, omega_dot_Sp, info


# -- common Run assembly ------------------------------------------------------------------
_MARKER = (
    Param("xp", 0.3, "m", "x'-component of the marker point r' fixed in the body"),
    Param("yp", 0.0, "m", "y'-component of the marker point r' fixed in the body"),
    Param("zp", 1.0, "m", "z'-component of the marker point r' fixed in the body"),
)
_RIGID_CONSERVED = {"T": "0.5*dot(omega, L)", "L2": "dot(L, L)", "L_x": "L[0]",
                    "L_y": "L[1]", "L_z": "L[2]"}


def body_frame(R: Array, omega_Sp: Array, omega_dot_Sp: Array) -> FrameMotion:
    """Build the body frame as S' with b = 0; ω̇ has the same S' components in both frames (2.6).

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitude.
    omega_Sp, omega_dot_Sp : (N, 3) float64
        (ω)' (rad/s) and (ω̇)' (rad/s²).

    Returns
    -------
    FrameMotion
    """
    zero = np.zeros((R.shape[0], 3))
    return FrameMotion(R=R, omega=to_S(R, omega_Sp), omega_dot=to_S(R, omega_dot_Sp), b=zero,
                       b_S=zero, b_SS=zero)


def rigid_run(t: Array, frame: FrameMotion, I: Array, marker: tuple[float, float, float],
              meta: dict[str, Any], scalars: dict[str, Array] | None = None) -> Run:
    """Assemble the Run of a marker fixed in the body, with L = I ω in S components (I.2).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    frame : FrameMotion
        The body frame.
    I : (3,) float64
        Principal moments, kg m².
    marker : tuple of 3 float
        r', S' components, m.
    meta : dict
        Run metadata.
    scalars : dict of str to (N,) float64, optional
        Extra series.

    Returns
    -------
    Run
    """
    n = t.shape[0]
    rp = to_S(frame.R, stack3(*marker, n))
    zero = np.zeros((n, 3))
    L = to_S(frame.R, np.asarray(I) * to_Sp(frame.R, frame.omega))
    # what L is, for the checker: (L)'_i = I'_i (ω)'_i in the principal axes of S' (I.2)
    meta["angular_momentum"] = "I omega"
    meta["inertia"] = [float(x) for x in np.broadcast_to(np.asarray(I, dtype=float), (3,))]
    phi, theta, psi = euler_zxz_from_R(frame.R)
    meta["euler_zxz"] = ["phi", "theta", "psi"]  # what these scalars are, for the checker
    out = {"phi": phi, "theta": theta, "psi": psi,
           "T": 0.5 * np.einsum("ni,ni->n", frame.omega, L)}
    out.update(scalars or {})
    return build_run(t, frame, ParticleMotion(rp, zero, zero), meta, L=L, scalars=out)


def _meta(params: dict[str, Any], conserved: dict[str, str], *,
          mass: float = 1.0, integration: dict[str, Any] | None = None,
          **extra: Any) -> dict[str, Any]:
    if integration is not None:
        extra["integration"] = integration
    return make_meta(params, mass=mass, special_case="SC1+SC2", inertial=True,
                     conserved=conserved, **extra)


# -- R1: torque-free axisymmetric rotor ---------------------------------------------------
def rotor_constants(I1: float, I3: float, omega: float, alpha: float) -> dict[str, float]:
    """Compute the rotor's constants (I.6.5-8), (I.6.19-25): Ω', L, θ = β, φ̇ = L/I'1, ψ̇ = −Ω'."""
    Omega_p = omega * math.cos(alpha) * (I3 - I1) / I1
    L = omega * math.hypot(I1 * math.sin(alpha), I3 * math.cos(alpha))
    theta = math.atan2(I1 * omega * math.sin(alpha), I3 * omega * math.cos(alpha))
    return {"Omega_p": Omega_p, "L": L, "theta": theta, "phi_dot": L / I1,
            "psi_dot": -Omega_p}



_EULER_UNITS = {"phi": "rad", "theta": "rad", "psi": "rad", "T": "J", "E": "J",
                "energy": "J", "lambda_axis": "rad"}
_EULER_ANGLES = {"phi": "azimuth", "psi": "spin"}
_AXIS_TOP = TopSpec("S", "S:e3", "symmetry axis e'3 seen from above in S: precession and "
                    "nutation")
_POLHODE = StoryPlot("omega_body", "ω in the body frame S' (polhode)", "rad/s",
                     (Line("ω x'", "Sp:omega:0"), Line("ω y'", "Sp:omega:1"),
                      Line("ω z'", "Sp:omega:2")))
ROTOR_DISPLAY = Display(
    story=(_POLHODE, StoryPlot("precession", "precession φ of the symmetry axis (unwrapped)",
                               "deg", (Line("φ", "scalar:phi"),))),
    tops=(_AXIS_TOP,), units=_EULER_UNITS, angles=_EULER_ANGLES, conserved=("T",))
BODY_DISPLAY = Display(
    story=(_POLHODE, StoryPlot("tilt", "tilt θ of e'3 from z", "deg",
                               (Line("θ", "scalar:theta"),))),
    tops=(_AXIS_TOP,), units=_EULER_UNITS, angles=_EULER_ANGLES, conserved=("T",))
TOP_DISPLAY = Display(
    story=(StoryPlot("nutation", "nutation: tilt θ of the symmetry axis", "deg",
                     (Line("θ (nutation)", "scalar:theta"),)),
           StoryPlot("precession", "precession φ of the symmetry axis (unwrapped)", "deg",
                     (Line("φ (precession)", "scalar:phi"),))),
    tops=(_AXIS_TOP,), units=_EULER_UNITS, angles=_EULER_ANGLES, conserved=("E",))
EQUINOX_DISPLAY = Display(
    story=(StoryPlot("precession", "ecliptic longitude λ of the spin axis vs the source's "
                     "rate Ω_p", "deg",
                     (Line("λ of the spin axis", "scalar:lambda_axis", 2.5),
                      Line("λ0 + Ω_p t (Ω_p ≈ −(3/2)(n²/ω_s) H cos ε)",
                           "rate:precession_rate_formula", 1.5)), compare=True),
           StoryPlot("tilt", "tilt θ of the spin axis from the equator's pole", "deg",
                     (Line("θ", "scalar:theta"),))),
    units=_EULER_UNITS, angles={**_EULER_ANGLES, "lambda_axis": "azimuth"})
DIPOLE_DISPLAY = Display(
    story=(StoryPlot("tilt", "angle θ of the dipole axis (−q → +q) from E", "deg",
                     (Line("θ", "scalar:theta"),)),
           StoryPlot("azimuth", "azimuth φ of the dipole axis about E (unwrapped)", "deg",
                     (Line("φ", "scalar:phi"),))),
    tops=(TopSpec("S", "S:e3", "the +q end seen from above, along E: the precessing rosette"),),
    units=_EULER_UNITS, angles=_EULER_ANGLES, conserved=("energy",),
    rod=True, field_arrow=("E", (0.0, 0.0, 1.0)))
LARMOR_DISPLAY = Display(
    story=(StoryPlot("azimuth", "azimuth of r in S and of r' in S' (unwrapped)", "deg",
                     (Line("azimuth of r in S", "azimuth:S:r"),
                      Line("azimuth of r' in S'", "azimuth:Sp:rp")), when="mode=charge"),
           StoryPlot("orbit_axis", "line of apsides of the orbit in S vs the Larmor rate "
                     "ω_L = −qB/2m", "deg",
                     (Line("azimuth of the apsides in S", "apsis:S:r",
                           2.5),
                      Line("ψ0 + ω_L t", "rate:larmor_rate", 1.5)), compare=True,
                     when="mode=charge"),
           StoryPlot("precession", "azimuth of ω about B vs the Larmor rate −γB", "deg",
                     (Line("azimuth of ω in S", "azimuth:S:omega", 2.5),
                      Line("φ0 − γ B t", "rate:larmor_rate", 1.5)), compare=True,
                     when="mode=rotor")),
    tops=(TopSpec("Sp", "Sp:rp", "Larmor: the path in S', turning at the Larmor rate, "
                  "from above", when="mode=charge"),
          TopSpec("S", "S:r", "the path in S from above: the precessing orbit",
                  when="mode=charge"),
          TopSpec("S", "S:omega", "the tip of ω seen from above in S: its precession about B",
                  when="mode=rotor")),
    conserved=("energy",))

@register(
    "rigid-rotor",
    display=ROTOR_DISPLAY,
    params=(
        Param("I1", 2.0, "kg m²", "principal moment I'1 = I'2", positive=True),
        Param("I3", 1.0, "kg m²", "principal moment I'3 about the symmetry axis",
              positive=True),
        Param("omega", 1.0, "rad/s", "|ω|, constant in a free axisymmetric rotor"),
        Param("alpha", math.radians(30.0), "rad", "angle α between ω and the symmetry "
              "axis e'3"),
    ) + _MARKER,
    section="R1: App. I.6 (I.6.5-8, I.6.19-29)",
    summary="torque-free axisymmetric rotor: ω and e'3 precess about the fixed L (closed form)",
    t_end=lambda p: 2 * (2 * math.pi / max(abs(rotor_constants(p["I1"], p["I3"], p["omega"],
                                                             p["alpha"])["phi_dot"]), 0.1)),
    steps=1001,
)
def rigid_rotor(t: Array, *, I1: float, I3: float, omega: float, alpha: float, xp: float,
                yp: float, zp: float) -> Run:
    """Simulate R1 in closed form.

    φ = (L/I'1) t, θ = β = atan[(I'1/I'3) tan α], ψ = −Ω't + π/2 with
    Ω' = ω cos α (I'3 − I'1)/I'1 (I.6.19-25); ω from the angle rates (H.4.4); L = L ẑ.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "rigid-rotor").

    Returns
    -------
    Run
    """
    c = rotor_constants(I1, I3, omega, alpha)
    n = t.shape[0]
    angles = (c["phi_dot"] * t, np.full(n, c["theta"]), c["psi_dot"] * t + math.pi / 2)
    rates = (np.full(n, c["phi_dot"]), np.zeros(n), np.full(n, c["psi_dot"]))
    frame = euler_frame(angles, rates, (np.zeros(n),) * 3)
    params = {"I1": I1, "I3": I3, "omega": omega, "alpha": alpha, "xp": xp, "yp": yp,
              "zp": zp}
    # L_x = L_y = 0 here: declared through L2 and L_z (a zero component has no scale)
    conserved = {"T": "0.5*dot(omega, L)", "L2": "dot(L, L)", "L_z": "L[2]",
                 "omega2": "dot(omega, omega)", "omega_3p": "Sp_omega[2]",
                 "cos_theta": "R[2,2]"}
    meta = _meta(params, conserved,
                 closed_form={k: float(v) for k, v in c.items()})
    return rigid_run(t, frame, np.array([I1, I1, I3]), (xp, yp, zp), meta)


# -- R2: torque-free asymmetric body ------------------------------------------------------
@register(
    "rigid-body",
    display=BODY_DISPLAY,
    params=(
        Param("I1", 1.0, "kg m²", "principal moment I'1", positive=True),
        Param("I2", 2.0, "kg m²", "principal moment I'2", positive=True),
        Param("I3", 3.0, "kg m²", "principal moment I'3", positive=True),
        Param("w1", 1e-3, "rad/s", "ω'1(0), body component of ω at t = 0"),
        Param("w2", 1.0, "rad/s", "ω'2(0), body component of ω at t = 0"),
        Param("w3", 1e-3, "rad/s", "ω'3(0), body component of ω at t = 0"),
    ) + _MARKER,
    section="R2: App. I.5 (I.5.1, I.5.7; Euler's equations I.4.4)",
    summary="torque-free asymmetric body, integrated (default: the tennis-racket flip about "
            "the middle axis)",
    t_end=40.0,
    steps=2001,
)
def rigid_body(t: Array, *, I1: float, I2: float, I3: float, w1: float, w2: float, w3: float,
               xp: float, yp: float, zp: float) -> Run:
    """Simulate R2: the free body, Euler's equations with N' = 0.

    Q̇ = Q[ω']×, Q(0) = 1 (S = S' at t = 0); 2T = Σ I'_i ω'_i² and L² = Σ I'_i² ω'_i² are
    conserved (I.5.1), L is fixed in S.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "rigid-body").

    Returns
    -------
    Run
    """
    I = np.array([I1, I2, I3])
    R, w, wd, integ = integrate_body(t, I, np.array([1.0, 0, 0, 0]), np.array([w1, w2, w3]), None)
    params = {"I1": I1, "I2": I2, "I3": I3, "w1": w1, "w2": w2, "w3": w3, "xp": xp, "yp": yp,
              "zp": zp}
    meta = _meta(params, dict(_RIGID_CONSERVED), integration=integ)
    return rigid_run(t, body_frame(R, w, wd), I, (xp, yp, zp), meta)


# -- R3: heavy symmetric top --------------------------------------------------------------
def top_torque(Mgr: float) -> FieldTorque:
    """Build the heavy top's torque N = r_cms e'3 × (−M g ẑ).

    ``N' = M g r_cms (R_12, −R_02, 0) = M g r_cms sinθ (cosψ, −sinψ, 0)`` in S' components
    (docs/scenarios.md, "heavy-top", from (H.3.12)); ``Mgr`` = M g r_cms, N m.
    """
    return FieldTorque(lambda _t: (0.0, 0.0, 1.0), g0=Mgr)


@register(
    "heavy-top",
    display=TOP_DISPLAY,
    params=(
        Param("I1", 1.0, "kg m²", "moment I'1 = I'2 about the pivot", positive=True),
        Param("I3", 0.4, "kg m²", "moment I'3 about the symmetry axis", positive=True),
        Param("M", 1.0, "kg", "mass M of the top", positive=True),
        Param("g", 1.0, "m/s²", "gravitational acceleration g (along −ẑ)"),
        Param("r_cms", 1.0, "m", "distance r_cms of the centre of mass from the pivot on e'3"),
        Param("theta0", 0.6, "rad", "initial tilt θ(0) of the symmetry axis from ẑ"),
        Param("theta_dot0", 0.0, "rad/s", "initial θ̇(0)"),
        Param("phi_dot0", 0.0, "rad/s", "initial precession rate φ̇(0)"),
        Param("psi_dot0", 20.0, "rad/s", "initial spin rate ψ̇(0)"),
    ) + _MARKER,
    section="R3: App. I.7 (I.7.4-20)",
    summary="heavy symmetric top on a fixed pivot, integrated (default: the cusp top)",
    t_end=5.0,
    steps=2001,
)
def heavy_top(t: Array, *, I1: float, I3: float, M: float, g: float, r_cms: float,
              theta0: float, theta_dot0: float, phi_dot0: float, psi_dot0: float, xp: float,
              yp: float, zp: float) -> Run:
    """Simulate R3: Euler's equations with the gravity torque.

    φ(0) = ψ(0) = 0, ω'(0) from the angle rates (H.4.7).  Conserved (I.7.6-7, I.7.20):
    E = T + M g r_cms cosθ, p_ψ = a I'1 = L'_3, p_φ = b I'1 = L_z.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "heavy-top").

    Returns
    -------
    Run
    """
    I = np.array([I1, I1, I3])
    w0 = euler_omega_Sp((0.0, theta0, 0.0), (phi_dot0, theta_dot0, psi_dot0))[0]
    R, w, wd, integ = integrate_body(t, I, quat_from_euler_zxz(0.0, theta0, 0.0), w0,
                              top_torque(M * g * r_cms))
    params = {"I1": I1, "I3": I3, "M": M, "g": g, "r_cms": r_cms, "theta0": theta0,
              "theta_dot0": theta_dot0, "phi_dot0": phi_dot0, "psi_dot0": psi_dot0, "xp": xp,
              "yp": yp, "zp": zp}
    conserved = {"E": "0.5*dot(omega, L) + M*g*r_cms*R[2,2]", "p_psi": "Sp_L[2]",
                 "p_phi": "L[2]"}
    meta = _meta(params, conserved, mass=M, integration=integ)
    frame = body_frame(R, w, wd)
    T = 0.5 * np.einsum("ni,ni->n", w, I * w)
    return rigid_run(t, frame, I, (xp, yp, zp), meta,
                     scalars={"E": T + M * g * r_cms * R[:, 2, 2]})


# -- R4: precession of the equinoxes ------------------------------------------------------
def sun_direction(t: Any, n: float, eps: float) -> tuple[Any, Any, Any]:
    """Compute R̂(t) = Rx(ε)(cos nt, sin nt, 0): the Sun's circular orbit tilted by ε.

    Parameters
    ----------
    t : float or (N,) float64
        Time, s.
    n : float
        Orbital rate, rad/s.
    eps : float
        Obliquity ε, rad.

    Returns
    -------
    tuple of 3 float or (N,) float64
        R̂, S components.
    """
    if isinstance(t, float):  # the scalar right-hand side: math is ~10x faster than numpy
        c, s = math.cos(n * t), math.sin(n * t)
    else:
        c, s = np.cos(n * t), np.sin(n * t)
    return c, math.cos(eps) * s, math.sin(eps) * s


def equinox_torque(n: float, eps: float, C_minus_A: float) -> FieldTorque:
    """Build the Sun's torque on the oblate Earth (I.8.7, vector form).

    N = (3GM/b³)(C − A)(R̂·ẑ')(R̂×ẑ') with GM/b³ = n², in S' components
    ``N' = 3n²(C − A) R̂'_3 (R̂'_2, −R̂'_1, 0)``.
    """
    return FieldTorque(lambda t: sun_direction(t, n, eps), g1=3.0 * n * n * C_minus_A)


def equinox_rate(n: float, omega_s: float, H: float, eps: float) -> float:
    """Return the averaged precession rate of the equinoxes, rad/s (I.8, [RECON]).

    Ω_p = −(3/2)(n²/ω_s)((C − A)/C) cos ε.
    """
    return -1.5 * n * n / omega_s * H * math.cos(eps)


def ecliptic_longitude(R: Array, eps: float) -> Array:
    """Compute the azimuth of the spin axis e'3 about the ecliptic pole Rx(ε)ẑ, from Rx(ε)x̂.

    Parameters
    ----------
    R : (N, 3, 3) float64
        Attitudes.
    eps : float
        Obliquity ε, rad.

    Returns
    -------
    (N,) float64
        The azimuth, rad, unwrapped in time.
    """
    e3 = R[:, 2, :]
    y_ecl = np.array([0.0, math.cos(eps), math.sin(eps)])
    return np.unwrap(np.arctan2(e3 @ y_ecl, e3[:, 0]))


@register(
    "equinoxes",
    display=EQUINOX_DISPLAY,
    params=(
        Param("n", 1.0, "rad/s", "orbital angular velocity of the Sun, n² = GM/b³",
              positive=True),
        Param("omega_s", 100.0, "rad/s", "Earth's spin ω'3 (scaled: the real ω_s/n ≈ 366)"),
        Param("H", 0.05, "", "dynamical flattening (C − A)/C (scaled; the Earth's is 0.00327)"),
        Param("C", 1.0, "kg m²", "polar moment C = I'3", positive=True),
        Param("epsilon", 23.44, "deg", "obliquity ε: tilt of the orbit about x̂",
              bounds=(0.0, 180.0)),
    ) + _MARKER,
    section="R4: App. I.8 (I.8.7)",
    summary="oblate Earth spun by the Sun's torque: retrograde precession of the equinoxes "
            "(scaled parameters)",
    t_end=lambda p: 2 * math.pi / p["n"],
    steps=4001,
)
def equinoxes(t: Array, *, n: float, omega_s: float, H: float, C: float, epsilon: float,
              xp: float, yp: float, zp: float) -> Run:
    """Simulate R4: Euler's equations with the torque (I.8.7).

    A = B = C(1 − H); S equatorial at t = 0, ω'(0) = ω_s e'3.  L'_3 = C ω'3 is conserved
    (N'_3 = 0); the spin axis precesses about the ecliptic pole at Ω_p ≈ −(3/2)(n²/ω_s) H cos ε.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "equinoxes").

    Returns
    -------
    Run
    """
    eps = math.radians(epsilon)
    A = C * (1.0 - H)
    if A <= 0:
        raise ParameterError(f"equinoxes: parameter H = {H!r} must be < 1 (A = C(1 − H) > 0)")
    I = np.array([A, A, C])
    R, w, wd, integ = integrate_body(t, I, np.array([1.0, 0, 0, 0]), np.array([0.0, 0.0, omega_s]),
                              equinox_torque(n, eps, C - A))
    params = {"n": n, "omega_s": omega_s, "H": H, "C": C, "epsilon": epsilon, "xp": xp,
              "yp": yp, "zp": zp}
    meta = _meta(params, {"L_3p": "Sp_L[2]"}, integration=integ,
                 precession_rate_formula=equinox_rate(n, omega_s, H, eps))
    return rigid_run(t, body_frame(R, w, wd), I, (xp, yp, zp), meta,
                     scalars={"lambda_axis": ecliptic_longitude(R, eps)})


# -- R5: electric dipole dumbbell ---------------------------------------------------------
def dipole_torque(p_E: float) -> FieldTorque:
    """Build the torque N = p × E with p = q d e'3, E = E ẑ.

    ``N' = q d E (−R_12, R_02, 0)`` in S' components; ``p_E`` = q d E, N m.
    """
    return FieldTorque(lambda _t: (0.0, 0.0, 1.0), g0=-p_E)


@register(
    "dipole-dumbbell",
    display=DIPOLE_DISPLAY,
    params=(
        Param("q", 1.0, "C", "charge ±q on the two ends", positive=True),
        Param("m", 1.0, "kg", "mass of each end", positive=True),
        Param("d", 0.5, "m", "rod length d", positive=True),
        Param("E", 2.0, "V/m", "uniform field E ẑ"),
        Param("theta0", 0.5, "rad", "initial angle θ(0) of the dipole axis e'3 from E"),
        Param("theta_dot0", 0.0, "rad/s", "initial θ̇(0)"),
        Param("phi_dot0", 1.0, "rad/s", "initial azimuthal rate φ̇(0) about E"),
    ),
    section="R5: App. I.10 ([RECON]: the spherical pendulum with g/l -> pE/I)",
    summary="electric dipole dumbbell in a uniform field: a spherical pendulum about E "
            "(integrated); the marker is the +q end",
    t_end=10.0,
    steps=2001,
)
def dipole_dumbbell(t: Array, *, q: float, m: float, d: float, E: float, theta0: float,
                    theta_dot0: float, phi_dot0: float) -> Run:
    """Simulate R5: the charged dumbbell in a uniform field.

    I'1 = I'2 = m d²/2, I'3 = 0, no spin about the rod (ω'3 = 0, so ψ̇ = −φ̇ cosθ); N = p × E.
    Conserved: E_tot = T − p·E = T − q d E cosθ and L_z = L·Ê.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "dipole-dumbbell").

    Returns
    -------
    Run
    """
    I = np.array([m * d * d / 2, m * d * d / 2, 0.0])
    rates = (phi_dot0, theta_dot0, -phi_dot0 * math.cos(theta0))
    w0 = euler_omega_Sp((0.0, theta0, 0.0), rates)[0]
    R, w, wd, integ = integrate_body(t, I, quat_from_euler_zxz(0.0, theta0, 0.0), w0,
                              dipole_torque(q * d * E))
    params = {"q": q, "m": m, "d": d, "E": E, "theta0": theta0, "theta_dot0": theta_dot0,
              "phi_dot0": phi_dot0}
    conserved = {"energy": "0.5*dot(omega, L) - q*d*E*R[2,2]", "L_z": "L[2]"}
    meta = _meta(params, conserved, mass=m, integration=integ,
                 pE_over_I=q * d * E / I[0])
    T = 0.5 * np.einsum("ni,ni->n", w, I * w)
    return rigid_run(t, body_frame(R, w, wd), I, (0.0, 0.0, d / 2), meta,
                     scalars={"energy": T - q * d * E * R[:, 2, 2]})


# -- R6: Larmor -----------------------------------------------------------------------------
def _larmor_rotor(t: Array, p: dict[str, Any]) -> Run:
    """Simulate R6 (a): a spherical rotor (I'1 = I'2 = I'3 = I) with μ = γL in B ẑ.

    ∂S L = γ L × B, so ω = L/I precesses about ẑ at Ω_L = −γB; with Q(0) = 1,
    ``Q(t) = Rz(Ω_L t) exp([ω(0) − Ω_L ẑ]× t)`` and ``ω(t) = Rz(Ω_L t) ω(0)`` exactly.
    """
    n = t.shape[0]
    Om = -p["gamma"] * p["B"]
    w0 = np.array([p["L0x"], p["L0y"], p["L0z"]]) / p["I"]
    Q = np.einsum("nij,njk->nik", Rz(Om * t), R_from_rotvec(np.outer(t, w0 - [0, 0, Om])))
    omega = np.einsum("nij,j->ni", Rz(Om * t), w0)
    omega_dot = Om * cross(stack3(0.0, 0.0, 1.0, n), omega)
    zero = np.zeros((n, 3))
    frame = FrameMotion(np.transpose(Q, (0, 2, 1)), omega, omega_dot, zero, zero, zero)
    conserved = dict(_RIGID_CONSERVED)
    del conserved["L_x"], conserved["L_y"]
    meta = _meta(p, conserved,
                 larmor_rate=Om)
    return rigid_run(t, frame, np.full(3, p["I"]), (p["xp"], p["yp"], p["zp"]), meta)


def _larmor_charge(t: Array, p: dict[str, Any]) -> Run:
    """Simulate R6 (b), Larmor's theorem: m r̈ = −m ω0² r + q ṙ×B in S.

    In S' rotating at ω_L = −(q/2m) B (common origin) the Coriolis force cancels the magnetic
    one, leaving m a' = F + m ω_L×(ω_L×r): an isotropic oscillator at √(ω0² + ω_L²) across B
    and ω0 along B, solved in closed form; S and S' coincide at t = 0.
    """
    n = t.shape[0]
    q, m, B, w0 = p["q"], p["mass"], p["B"], p["omega0"]
    wL = -q * B / (2 * m)
    r0 = np.array([p["x0"], p["y0"], p["z0"]])
    v0p = np.array([p["vx0"], p["vy0"], p["vz0"]]) - np.cross([0, 0, wL], r0)  # (6.6c)
    Om = np.array([math.hypot(w0, wL)] * 2 + [abs(w0)])
    c, s = np.cos(np.outer(t, Om)), np.sin(np.outer(t, Om))
    sinc = np.outer(t, np.ones(3)) * np.sinc(np.outer(t, Om) / np.pi)  # sin(Ωt)/Ω
    rp, vp = r0 * c + v0p * sinc, -r0 * Om * s + v0p * c
    ap = -(Om**2) * rp
    R = Rz(-wL * t)  # Q = Rz(ω_L t)
    zero = np.zeros((n, 3))
    frame = FrameMotion(R, stack3(0.0, 0.0, wL, n), zero, zero, zero, zero)
    motion = ParticleMotion(to_S(R, rp), to_S(R, vp), to_S(R, ap))
    r_S = motion.x
    v_S = motion.x_d + cross(frame.omega, r_S)  # (6.6c) with b = 0
    force = -m * w0 * w0 * r_S + q * cross(v_S, stack3(0.0, 0.0, B, n))
    conserved = {"energy": "0.5*m*dot(v_S, v_S) + 0.5*m*omega0**2*dot(r, r)",
                 "p_phi": "L[2] + 0.5*q*B*(r[0]**2 + r[1]**2)"}
    f_perp = math.hypot(w0, wL)
    meta = make_meta(p, mass=m, special_case="SC1+SC2", inertial=True,
                     conserved=conserved, larmor_rate=wL,
                     mode_frequencies=[f_perp + abs(wL), abs(f_perp - abs(wL))])
    return build_run(t, frame, motion, meta, force=force)


@register(
    "larmor",
    display=LARMOR_DISPLAY,
    params=(
        Param("mode", "charge", "", "charge: Larmor's theorem for a charged particle on a "
              "spring in B; rotor: a magnetic-dipole rotor μ = γL precessing in B",
              kind="choice", choices=("charge", "rotor")),
        Param("B", 0.4, "T", "uniform field B ẑ (the rotor test of docs/scenarios.md uses 2)"),
        Param("q", 1.0, "C", "charge q (mode charge)"),
        Param("mass", 1.0, "kg", "particle mass m (mode charge)", positive=True),
        Param("omega0", 1.0, "rad/s", "harmonic central force F = −m ω0² r (mode charge)",
              nonnegative=True),
        Param("x0", 1.0, "m", "r(0) x-component (mode charge)"),
        Param("y0", 0.0, "m", "r(0) y-component (mode charge)"),
        Param("z0", 0.3, "m", "r(0) z-component (mode charge)"),
        Param("vx0", 0.0, "m/s", "v(0) x-component (mode charge)"),
        Param("vy0", 0.5, "m/s", "v(0) y-component (mode charge)"),
        Param("vz0", 0.1, "m/s", "v(0) z-component (mode charge)"),
        Param("gamma", 0.5, "rad/(s T)", "gyromagnetic ratio γ, μ = γL (mode rotor)"),
        Param("I", 1.0, "kg m²", "moment of inertia of the spherical rotor (mode rotor)",
              positive=True),
        Param("L0x", 1.0, "kg m²/s", "L(0) x-component (mode rotor)"),
        Param("L0y", 0.0, "kg m²/s", "L(0) y-component (mode rotor)"),
        Param("L0z", 1.0, "kg m²/s", "L(0) z-component (mode rotor)"),
    ) + _MARKER,
    section="R6: App. I.11 ([RECON]: Larmor precession, Larmor's theorem)",
    summary="Larmor: a charged particle seen from the Larmor frame (mode charge), or a "
            "magnetic-dipole rotor precessing at −γB (mode rotor)",
    t_end=lambda p: (20.0 if p["mode"] == "charge"
                     else 2 * math.pi / max(abs(p["gamma"] * p["B"]), 0.1)),
    steps=2001,
)
def larmor(t: Array, **p: Any) -> Run:
    """Simulate R6: (a) the rotor or (b) the charged particle, both closed forms with b = 0.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "larmor").

    Returns
    -------
    Run
    """
    if p["mode"] == "rotor":
        return _larmor_rotor(t, p)
    return _larmor_charge(t, p)
