"""The turntable scenarios T0-T4 (§15, §8.2, §8.3; docs/scenarios.md, "Turntable").

S is the turntable case, origin at the spindle; S' is glued to the turntable at distance b
from it, φ(t) = φ0 + ω t + ω̇ t²/2 (15.10), ``R = Rz(−φ)`` (15.2.4), b by (15.12): Special
Case #1 (4.4).  Every motion is a closed form differentiated by hand; the rest follows from
the forward (or the inverse) problem.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rotframes.display import Display, Line, StoryPlot, TopSpec
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, to_S
from rotframes.rotations import Rz
from rotframes.run import Run
from rotframes.scenarios.base import (
    Param,
    build_run,
    make_meta,
    register,
    stack3,
)

_COMMON = (
    Param("omega", 1.0, "rad/s", "turntable angular velocity ω at t = 0"),
    Param("omega_dot", 0.0, "rad/s²", "constant angular acceleration ω̇ (Euler terms)"),
    Param("b", 0.5, "m", "distance of the S' origin from the spindle (15.12)", nonnegative=True),
    Param("phi0", 0.0, "rad", "turntable angle φ0 at t = 0 (15.10)"),
    Param("mass", 1.0, "kg", "particle mass m", positive=True),
)


def _common(**overrides: Any) -> tuple[Param, ...]:
    return tuple(Param(p.name, overrides.get(p.name, p.default), p.unit, p.doc, p.kind,
                       p.choices, p.positive, p.nonnegative) for p in _COMMON)


def turntable_frame(t: Array, omega: float, omega_dot: float, b: float, phi0: float
                    ) -> tuple[FrameMotion, Array]:
    """Build the turntable frame motion; b, ḃ_S, b̈_S differentiated from (15.12).

    The geometry of (15.4c), (15.8): S' glued to the turntable, its origin at distance b
    from the spindle, e'_2 pointing at the spindle.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    omega, omega_dot : float
        ω(0) (rad/s) and the constant ω̇ (rad/s²).
    b : float
        Distance of the S' origin from the spindle, m.
    phi0 : float
        φ(0), rad.

    Returns
    -------
    frame : FrameMotion
    phi : (N,) float64
        φ(t), rad (15.10).
    """
    n = t.shape[0]
    phi = phi0 + omega * t + 0.5 * omega_dot * t * t
    w = omega + omega_dot * t
    c, s = np.cos(phi), np.sin(phi)
    frame = FrameMotion(
        R=Rz(-phi),
        omega=stack3(0.0, 0.0, w, n),
        omega_dot=stack3(0.0, 0.0, omega_dot, n),
        b=stack3(b * s, -b * c, 0.0, n),
        b_S=stack3(b * w * c, b * w * s, 0.0, n),
        b_SS=stack3(b * omega_dot * c - b * w * w * s, b * omega_dot * s + b * w * w * c, 0.0, n),
    )
    return frame, phi


def _special_case(b: float) -> str:
    return "SC1+SC2" if b == 0.0 else "SC1"


def _in_S(frame: FrameMotion, *vectors_Sp: Array) -> ParticleMotion:
    """Convert a natural S' motion given in S' components to S components."""
    return ParticleMotion(*(to_S(frame.R, v) for v in vectors_Sp))


def _revolution(p: dict[str, Any]) -> float:
    return 2 * math.pi / abs(p["omega"]) if p["omega"] else 10.0



#: What the viewers show of every turntable problem (docs/viewer.md): the path in S from above
#: (the figures of §15), the path in S', and the two distances the problems are told in.
TURNTABLE_DISPLAY = Display(
    story=(StoryPlot("distances", "distance |r| from the spindle O and |r'| from O'", "m",
                     (Line("|r| (from O)", "S:r:norm"), Line("|r'| (from O')", "Sp:rp:norm"))),),
    tops=(TopSpec("S", "S:r", "the path in S seen from above (§15)"),
          TopSpec("Sp", "Sp:rp", "the path in S' seen from above")),
)

@register(
    "turntable-rest",
    display=TURNTABLE_DISPLAY, sliceable=True,
    params=_common() + (
        Param("x0", 1.0, "m", "x'0 of the fixed point r'0 in S'"),
        Param("y0", 0.0, "m", "y'0 of the fixed point r'0 in S'"),
    ),
    section="T0: §4.6, §8.2",
    summary="a particle at rest on the turntable (v' = a' = 0)",
    t_end=_revolution,
)
def turntable_rest(t: Array, *, omega: float, omega_dot: float, b: float, phi0: float,
                   mass: float, x0: float, y0: float) -> Run:
    """Simulate T0: r' = r'0 constant in S', v' = a' = 0.

    a = ω̇×r + ω×(ω×r) (8.2.4).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "turntable-rest").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    frame, _ = turntable_frame(t, omega, omega_dot, b, phi0)
    zero = np.zeros((n, 3))
    motion = _in_S(frame, stack3(x0, y0, 0.0, n), zero, zero)
    meta = make_meta(locals_params(omega, omega_dot, b, phi0, mass,
                                                     x0=x0, y0=y0),
                     mass=mass, special_case=_special_case(b), inertial=True)
    return build_run(t, frame, motion, meta)


def locals_params(omega: float, omega_dot: float, b: float, phi0: float, mass: float,
                  **rest: Any) -> dict[str, Any]:
    """Build the parameter dict stored in the metadata."""
    return {"omega": omega, "omega_dot": omega_dot, "b": b, "phi0": phi0, "mass": mass, **rest}


@register(
    "turntable-ant",
    display=TURNTABLE_DISPLAY, sliceable=True,
    params=_common() + (
        Param("r0", 1.0, "m", "initial distance r'0 from the S' origin", nonnegative=True),
        Param("V", 0.1, "m/s", "crawling speed toward the S' origin"),
        Param("theta0", 0.0, "rad", "direction θ'0 of the radial line in S'"),
    ),
    section="T1: §15.1 (Problem 1)",
    summary="an ant crawls radially at speed V toward the S' origin",
    t_end=lambda p: p["r0"] / p["V"] if p["V"] > 0 and p["r0"] > 0 else 10.0,
)
def turntable_ant(t: Array, *, omega: float, omega_dot: float, b: float, phi0: float,
                  mass: float, r0: float, V: float, theta0: float) -> Run:
    """Simulate T1 (15.1.3-7): the ant walking straight in S'.

    r' = (r'0 − Vt)(cosθ', sinθ', 0), v' = −V(cosθ', sinθ', 0), a' = 0.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "turntable-ant").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    frame, _ = turntable_frame(t, omega, omega_dot, b, phi0)
    u = stack3(math.cos(theta0), math.sin(theta0), 0.0, n)
    motion = _in_S(frame, (r0 - V * t)[:, None] * u, -V * u, np.zeros((n, 3)))
    meta = make_meta(locals_params(omega, omega_dot, b, phi0, mass,
                                                    r0=r0, V=V, theta0=theta0),
                     mass=mass, special_case=_special_case(b), inertial=True)
    return build_run(t, frame, motion, meta)


@register(
    "turntable-spiral",
    display=TURNTABLE_DISPLAY, sliceable=True,
    params=_common(b=3.0) + (
        Param("r0", 2.0, "m", "initial distance r'0 from the S' origin", nonnegative=True),
        Param("V", 0.4, "m/s", "radial speed toward the S' origin"),
        Param("Omega", 6.0, "rad/s", "angular rate Ω of the ant about the S' origin"),
    ),
    section="T2: §15.2 (Problem 2)",
    summary="an ant spirals in at radial speed V and angular rate Ω",
    t_end=lambda p: (p["r0"] / p["V"] if p["V"] > 0 and p["r0"] > 0
                     else (4 * math.pi / abs(p["omega"]) if p["omega"] else 10.0)),
    steps=2001,
)
def turntable_spiral(t: Array, *, omega: float, omega_dot: float, b: float, phi0: float,
                     mass: float, r0: float, V: float, Omega: float) -> Run:
    """Simulate T2 (15.2.1): the ant on a spiral in S'.

    r' = Rz(Ωt)(r'0−Vt, 0, 0), v' = Rz(Ωt)(−V, Ω(r'0−Vt), 0), a' = Rz(Ωt)(−Ω²(r'0−Vt), −2ΩV, 0),
    all in S' components.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "turntable-spiral").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    frame, _ = turntable_frame(t, omega, omega_dot, b, phi0)
    rho = r0 - V * t
    Rot = Rz(Omega * t)
    rp = np.einsum("nij,nj->ni", Rot, stack3(rho, 0.0, 0.0, n))
    vp = np.einsum("nij,nj->ni", Rot, stack3(-V, Omega * rho, 0.0, n))
    ap = np.einsum("nij,nj->ni", Rot, stack3(-Omega * Omega * rho, -2 * Omega * V, 0.0, n))
    motion = _in_S(frame, rp, vp, ap)
    meta = make_meta(locals_params(omega, omega_dot, b, phi0, mass,
                                                       r0=r0, V=V, Omega=Omega),
                     mass=mass, special_case=_special_case(b), inertial=True)
    return build_run(t, frame, motion, meta)


def _circle_time(x0: float, y0: float, V: float, theta: float, radius: float = 1.0) -> float:
    """Return the time for r0 + V t n̂ to reach the circle |r| = radius, s (§15.3 plot lengths)."""
    nx, ny = math.cos(theta), math.sin(theta)
    proj = x0 * nx + y0 * ny
    disc = proj * proj - (x0 * x0 + y0 * y0 - radius * radius)
    if V <= 0 or disc < 0:
        return 5.0
    t = (-proj + math.sqrt(disc)) / V
    return t if t > 0 else 5.0


@register(
    "turntable-flying-ant",
    display=TURNTABLE_DISPLAY, sliceable=True,
    params=_common(b=0.0) + (
        Param("x0", -0.5, "m", "start x0 in S"),
        Param("y0", 0.0, "m", "start y0 in S"),
        Param("V", 0.85, "m/s", "speed of the straight flight in S", nonnegative=True),
        Param("theta", math.pi / 2, "rad", "direction θ of the flight in S"),
    ),
    section="T3: §15.3 (Problem 3, inverse problem)",
    summary="an ant flies in a straight line in S; its path in S' (inverse problem)",
    t_end=lambda p: _circle_time(p["x0"], p["y0"], p["V"], p["theta"]),
)
def turntable_flying_ant(t: Array, *, omega: float, omega_dot: float, b: float, phi0: float,
                         mass: float, x0: float, y0: float, V: float, theta: float) -> Run:
    """Simulate T3 (15.3.1-2): the ant flying straight in S.

    r = r0 + V t n̂, v = V n̂, a = 0 in S; r', v', a' by (13.3.2a,b,d).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "turntable-flying-ant").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    frame, _ = turntable_frame(t, omega, omega_dot, b, phi0)
    nx, ny = math.cos(theta), math.sin(theta)
    motion = ParticleMotion(stack3(x0 + V * t * nx, y0 + V * t * ny, 0.0, n),
                            stack3(V * nx, V * ny, 0.0, n), np.zeros((n, 3)))
    meta = make_meta(locals_params(omega, omega_dot, b, phi0, mass, x0=x0, y0=y0, V=V,
                                   theta=theta),
                     mass=mass, special_case=_special_case(b), inertial=True, problem="inverse")
    return build_run(t, frame, motion, meta, problem="inverse", force=np.zeros((n, 3)))


_PUCK_DIRECTIONS = {"black": (0.0, 1.0), "red": (0.0, -1.0), "orange": (-1.0, 0.0),
                    "blue": (1.0, 0.0)}


@register(
    "turntable-projectiles",
    display=TURNTABLE_DISPLAY, sliceable=True,
    params=(
        Param("a", 1.0, "m", "launch radius: the launcher sits at (a, 0) in S'",
              nonnegative=True),
        Param("omega", 1.0, "rad/s", "turntable angular velocity ω at t = 0"),
        Param("omega_dot", 0.0, "rad/s²", "constant angular acceleration ω̇ (Euler terms)"),
        Param("Vp", 1.0, "m/s", "launch speed V' relative to the turntable", nonnegative=True),
        Param("puck", "black", "", "launch direction in S': black +y', red −y', orange −x', "
              "blue +x'", kind="choice", choices=tuple(_PUCK_DIRECTIONS)),
        Param("mass", 1.0, "kg", "puck mass m", positive=True),
    ),
    section="T4: §8.3, §15.4 (Problem 4)",
    summary="a puck launched from the turntable flies freely in S (b = 0)",
    t_end=3.0,
)
def turntable_projectiles(t: Array, *, a: float, omega: float, omega_dot: float, Vp: float,
                          puck: str, mass: float) -> Run:
    """Simulate T4: a puck launched on the turntable.

    Launched at r'(0) = (a, 0, 0) with v'(0) = V' along the puck's direction; then r = r0 + v0 t
    in S with v0 = v'(0) + ω×r0 (6.6c), i.e. the S launch data of §15.4.

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "turntable-projectiles").

    Returns
    -------
    Run
    """
    n = t.shape[0]
    frame, _ = turntable_frame(t, omega, omega_dot, 0.0, 0.0)
    dx, dy = _PUCK_DIRECTIONS[puck]
    v0x, v0y = Vp * dx, Vp * dy + omega * a  # ω×r0 = (0, ωa, 0); S = S' axes at t = 0
    motion = ParticleMotion(stack3(a + v0x * t, v0y * t, 0.0, n), stack3(v0x, v0y, 0.0, n),
                            np.zeros((n, 3)))
    meta = make_meta({"a": a, "omega": omega, "omega_dot": omega_dot, "Vp": Vp, "puck": puck,
                      "mass": mass},
                     mass=mass, special_case="SC1+SC2", inertial=True, problem="inverse")
    return build_run(t, frame, motion, meta, problem="inverse", force=np.zeros((n, 3)))
