"""The frame algebra against hand-worked cases and sympy.physics.vector (independent)."""

from __future__ import annotations

import numpy as np
import sympy as sp
from sympy.physics.vector import Point, ReferenceFrame, dynamicsymbols  # noqa: F401

from rotframes.kinematics import (
    FrameMotion,
    ParticleMotion,
    cross,
    forward,
    inverse,
    omega_from_attitude,
    skew,
    to_S,
    to_Sp,
    unskew,
)


def test_cross_and_skew_agree_with_numpy():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(2, 50, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", skew(a), b), np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(unskew(skew(a)), a, atol=0)


def test_components_round_trip_and_row_convention():
    # e'_1 of R = Rz(-phi) is (cos phi, sin phi, 0) in S: row 0 of R.
    phi = 0.3
    c, s = np.cos(phi), np.sin(phi)
    R = np.array([[[c, s, 0], [-s, c, 0], [0, 0, 1.0]]])
    e1p_S = np.array([[c, s, 0.0]])
    np.testing.assert_allclose(to_Sp(R, e1p_S), [[1, 0, 0]], atol=1e-16)
    x = np.array([[0.2, -1.0, 3.0]])
    np.testing.assert_allclose(to_S(R, to_Sp(R, x)), x, atol=1e-15)


def test_omega_from_attitude_spin_about_z():
    w = 0.7
    t = np.array([0.4])
    phi = w * t
    c, s = np.cos(phi), np.sin(phi)
    R = np.array([[[c[0], s[0], 0], [-s[0], c[0], 0], [0, 0, 1.0]]])
    Rd = w * np.array([[[-s[0], c[0], 0], [-c[0], -s[0], 0], [0, 0, 0.0]]])
    w_S, w_Sp = omega_from_attitude(R, Rd)
    np.testing.assert_allclose(w_S, [[0, 0, w]], atol=1e-15)
    np.testing.assert_allclose(w_Sp, [[0, 0, w]], atol=1e-15)


def _sympy_reference(t0: float) -> dict[str, np.ndarray]:
    """Every catalogue vector at t0 from sympy.physics.vector, a general motion."""
    t = dynamicsymbols._t
    S = ReferenceFrame("S")
    phi, th, psi = 0.3 + 0.7 * t + 0.2 * t**2, 0.5 + 0.3 * sp.sin(2 * t), -0.4 * t + 0.1 * t**3
    Sp = S.orientnew("Sp", "Body", (phi, th, psi), "ZXZ")
    b = (1 + sp.cos(t)) * S.x + sp.sin(3 * t) / 2 * S.y + t**2 / 5 * S.z
    rp = (2 - t) * Sp.x + sp.sin(t) * Sp.y + sp.cos(2 * t) / 3 * Sp.z
    r = b + rp
    out = {
        "b": b, "b_S": b.dt(S), "b_Sp": b.dt(Sp), "b_SS": b.dt(S).dt(S),
        "b_SSp": b.dt(Sp).dt(S), "b_SpS": b.dt(S).dt(Sp), "b_SpSp": b.dt(Sp).dt(Sp),
        "r": r, "rp": rp, "v_S": r.dt(S), "v_Sp": r.dt(Sp), "vp_S": rp.dt(S),
        "vp_Sp": rp.dt(Sp),
        "a_SS": r.dt(S).dt(S), "a_SSp": r.dt(Sp).dt(S), "a_SpS": r.dt(S).dt(Sp),
        "a_SpSp": r.dt(Sp).dt(Sp), "ap_SS": rp.dt(S).dt(S), "ap_SSp": rp.dt(Sp).dt(S),
        "ap_SpS": rp.dt(S).dt(Sp), "ap_SpSp": rp.dt(Sp).dt(Sp),
        "omega": Sp.ang_vel_in(S), "omega_dot": Sp.ang_vel_in(S).dt(S),
    }
    vals = {k: np.array([float(sp.N(v.dot(e).subs(t, t0))) for e in (S.x, S.y, S.z)])
            for k, v in out.items()}
    Rm = Sp.dcm(S)  # rows: e'_n in S components
    vals["R"] = np.array(Rm.subs(t, t0).evalf(), dtype=float)
    # natural S' motion in S components, the inputs of the forward problem
    return vals


def test_forward_and_inverse_match_sympy_physics_vector():
    """docs/physics.md's forward and inverse problems vs an independent symbolic computation."""
    for t0 in (0.0, 0.8, 1.7):
        ref = _sympy_reference(t0)
        one = {k: v[None, :] for k, v in ref.items() if k != "R"}
        frame = FrameMotion(ref["R"][None], one["omega"], one["omega_dot"], one["b"],
                            one["b_S"], one["b_SS"])
        fwd = forward(frame, ParticleMotion(one["rp"], one["vp_Sp"], one["ap_SpSp"]))
        inv = inverse(frame, ParticleMotion(one["r"], one["v_S"], one["a_SS"]))
        for name, val in ref.items():
            if name == "R":
                continue
            scale = max(1.0, float(np.abs(val).max()))
            np.testing.assert_allclose(fwd[name][0], val, rtol=0, atol=1e-12 * scale,
                                       err_msg=f"forward {name} at t={t0}")
            np.testing.assert_allclose(inv[name][0], val, rtol=0, atol=1e-12 * scale,
                                       err_msg=f"inverse {name} at t={t0}")
