"""Rigid bodies R1-R6 (App. I) against the source's closed forms and docs/scenarios.md numbers.

Expected values come from the printed closed forms or numbers, from constants of the motion
evaluated here by hand from S' components, or from an independent integration in the test
(Euler's equations for ω' alone, the spherical-pendulum form of the dumbbell, the charged
particle in S), never from the code path that produced the Run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import rotframes
from rotframes.schemas.catalogue import CATALOGUE


def _slope(t, y):
    return float(np.polyfit(t, y, 1)[0])


# -- R1 -------------------------------------------------------------------------------------
@pytest.mark.parametrize("I1, I3, Omega_p, theta_deg, L, phi_dot", [
    (2.0, 1.0, -0.433013, 49.1066, 1.322876, 0.661438),  # prolate
    (1.0, 2.0, 0.866025, 16.1021, 1.802776, 1.802776),   # oblate
])
def test_rotor_source_numbers(I1, I3, Omega_p, theta_deg, L, phi_dot):
    """Ω' = ω cos α (I'3 − I'1)/I'1, θ = atan((I'1/I'3) tan α), φ̇ = L/I'1 (I.6.5-8, I.6.19-25)."""
    alpha = math.radians(30.0)
    run = rotframes.simulate("rigid-rotor", I1=I1, I3=I3, omega=1.0, alpha=alpha, steps=801)
    t, w = run.t, run.in_Sp("omega")
    # ω' = ω (sinα cos Ω't, sinα sin Ω't, cos α)
    np.testing.assert_allclose(_slope(t, np.unwrap(np.arctan2(w[:, 1], w[:, 0]))), Omega_p,
                               atol=1e-6)
    np.testing.assert_allclose(np.hypot(w[:, 0], w[:, 1]), 0.5, atol=1e-14)
    theta = np.degrees(np.arccos(run.R[:, 2, 2]))
    np.testing.assert_allclose(theta, theta_deg, atol=1e-4)
    assert (theta_deg > 30.0) == (I1 > I3)  # prolate: θ > α; oblate: θ < α
    # L = L ẑ fixed in S, |L| = ω √(I'1² sin²α + I'3² cos²α)
    np.testing.assert_allclose(run["L"], np.tile([0.0, 0.0, L], (run.n, 1)), atol=1e-6)
    np.testing.assert_allclose(run["L"][:, :2], 0.0, atol=1e-14)
    # e'3 (row 3 of R) precesses about ẑ at φ̇ = L/I'1
    az = np.unwrap(np.arctan2(run.R[:, 2, 1], run.R[:, 2, 0]))
    np.testing.assert_allclose(_slope(t, az), phi_dot, atol=1e-6)
    # Euler's equations with N = 0 (I.4.4): I ω̇' + ω'×(Iω') = 0
    I = np.array([I1, I1, I3])
    res = I * run.in_Sp("omega_dot") + np.cross(w, I * w)
    np.testing.assert_allclose(res, 0.0, atol=1e-14)


# -- R2 -------------------------------------------------------------------------------------
def _euler_free(t, w, I):
    I1, I2, I3 = I
    return [(I2 - I3) / I1 * w[1] * w[2], (I3 - I1) / I2 * w[2] * w[0],
            (I1 - I2) / I3 * w[0] * w[1]]


def test_rigid_body_tennis_racket_flip_and_invariants():
    """I' = (1, 2, 3), ω'(0) = (1e-3, 1, 1e-3): ω'2 flips; 2T, L² (I.5.1) and L conserved."""
    run = rotframes.simulate("rigid-body")
    w, I = run.in_Sp("omega"), np.array([1.0, 2.0, 3.0])
    assert w[0, 1] == 1.0 and w[:, 1].min() < -0.999 and w[:, 1].max() > 0.999
    flip = run.t[np.argmax(w[:, 1] < 0)]
    assert 5.0 < flip < 30.0
    T2, L2 = np.sum(I * w * w, 1), np.sum((I * w) ** 2, 1)
    np.testing.assert_allclose(T2, T2[0], rtol=1e-10)
    np.testing.assert_allclose(L2, L2[0], rtol=1e-10)
    L_S = np.einsum("nji,nj->ni", run.R, I * w)  # (L) = Rᵀ (L)'
    np.testing.assert_allclose(L_S, np.tile(L_S[0], (run.n, 1)), rtol=0, atol=1e-10)
    np.testing.assert_allclose(run["L"], L_S, atol=1e-13)
    # an independent integration of Euler's equations for ω' alone
    ref = solve_ivp(_euler_free, (0, run.t[-1]), w[0], method="LSODA", t_eval=run.t,
                    rtol=1e-12, atol=1e-14, args=(I,))
    np.testing.assert_allclose(w, ref.y.T, atol=1e-6)


@pytest.mark.parametrize("w0, axis", [((1.0, 1e-3, 1e-3), 0), ((1e-3, 1e-3, 1.0), 2)])
def test_rigid_body_stable_about_largest_and_smallest_axes(w0, axis):
    run = rotframes.simulate("rigid-body", w1=w0[0], w2=w0[1], w3=w0[2], steps=401)
    assert run.in_Sp("omega")[:, axis].min() > 0.99


# -- R3 -------------------------------------------------------------------------------------
def _top_roots():
    """Roots of (I.7.16) u̇² = (1 − u²)(α − βu) − (b − au)² for the cusp top."""
    I1, I3, Mgr, th0, psid = 1.0, 0.4, 1.0, 0.6, 20.0
    a = I3 * psid / I1
    b = I3 * math.cos(th0) * psid / I1
    alpha, beta = 2 * Mgr * math.cos(th0) / I1, 2 * Mgr / I1
    poly = np.polysub(np.polymul([-1, 0, 1], [-beta, alpha]), np.polymul([-a, b], [-a, b]))
    u = np.sort(np.roots(poly).real)
    return a, b, u


def test_heavy_top_constants_and_nutation_band():
    """E = T + M g r_cms cosθ, p_ψ = L'_3 = aI'1, p_φ = L_z = bI'1 (I.7.6-7); θ between
    the roots of (I.7.16): [0.60000, 0.61835]; φ̇ = (b − a cosθ)/sin²θ (I.7.9)."""
    run = rotframes.simulate("heavy-top")
    I = np.array([1.0, 1.0, 0.4])
    w, R = run.in_Sp("omega"), run.R
    E = 0.5 * np.sum(I * w * w, 1) + R[:, 2, 2]
    p_psi = I[2] * w[:, 2]
    p_phi = np.einsum("ni,ni->n", R[:, :, 2], I * w)  # (L)_z = Σ_i R_i3 (L)'_i
    for series, tol in ((E, 1e-10), (p_psi, 1e-12), (p_phi, 1e-10)):
        np.testing.assert_allclose(series, series[0], rtol=0, atol=tol)
    a, b, u = _top_roots()
    np.testing.assert_allclose([a, b], [8.0, 6.6027], atol=1e-4)
    np.testing.assert_allclose(p_psi, a, atol=1e-12)
    np.testing.assert_allclose(p_phi, b, atol=1e-10)
    np.testing.assert_allclose(u[:2], [0.814834, 0.825336], atol=1e-6)
    theta = np.arccos(R[:, 2, 2])
    th_lo, th_hi = math.acos(u[1]), math.acos(u[0])
    np.testing.assert_allclose([th_lo, th_hi], [0.60000, 0.61835], atol=1e-5)
    assert theta.min() >= th_lo - 1e-9 and theta.max() <= th_hi + 1e-9
    assert theta.max() > th_hi - 1e-5  # the band is filled (cusps reach θ1, bottoms θ2)
    # (I.7.9) against φ̇ from the body rates (inverse kinematics of App. H)
    psi = np.arctan2(R[:, 0, 2], R[:, 1, 2])
    phi_dot = (w[:, 0] * np.sin(psi) + w[:, 1] * np.cos(psi)) / np.sin(theta)
    np.testing.assert_allclose(phi_dot, (b - a * np.cos(theta)) / np.sin(theta) ** 2,
                               atol=1e-9)
    assert phi_dot.min() > -1e-6  # cusps: φ̇ touches 0 at θ1 without changing sign
    # mean precession 0.1261 (fast-top estimate M g r_cms/(I'3 ω'3) = 0.125)
    assert abs(_slope(run.t, np.unwrap(np.arctan2(R[:, 2, 0], -R[:, 2, 1]))) - 0.1261) < 3e-3


# -- R4 -------------------------------------------------------------------------------------
def test_equinox_precession_rate():
    """Ω_p = −(3/2)(n²/ω_s)((C − A)/C) cos ε = −6.8811e-4 on the scaled parameters."""
    run = rotframes.simulate("equinoxes")
    t, R, eps = run.t, run.R, math.radians(23.44)
    formula = -1.5 * 1.0 / 100.0 * 0.05 * math.cos(eps)
    np.testing.assert_allclose(formula, -6.8811e-4, rtol=1e-4)
    # azimuth of the spin axis about the ecliptic pole, fitted with the semi-annual term
    e3 = R[:, 2, :]
    lam = np.unwrap(np.arctan2(e3[:, 1] * math.cos(eps) + e3[:, 2] * math.sin(eps), e3[:, 0]))
    A = np.stack([np.ones_like(t), t, np.sin(2 * t), np.cos(2 * t)], axis=1)
    rate = np.linalg.lstsq(A, lam, rcond=None)[0][1]
    assert rate < 0  # retrograde
    np.testing.assert_allclose(rate, formula, rtol=1e-3)
    # L'_3 = C ω'3 conserved (N'_3 = 0)
    np.testing.assert_allclose(run.in_Sp("L")[:, 2], 100.0, rtol=1e-13)


def test_equinox_torque_is_dL_dt(fd):
    """∂S L = N with N = 3n²(C − A)(R̂·ẑ')(R̂×ẑ') (I.8.7), R̂ the Sun's direction in S."""
    run = rotframes.simulate("equinoxes", t_end=0.5, steps=1001)
    t, eps = run.t, math.radians(23.44)
    sun = np.stack([np.cos(t), math.cos(eps) * np.sin(t), math.sin(eps) * np.sin(t)], 1)
    z = run.R[:, 2, :]
    N = 3 * 0.05 * np.sum(sun * z, 1)[:, None] * np.cross(sun, z)
    core, dL = fd(t, run["L"])
    np.testing.assert_allclose(dL, N[core], atol=1e-8)


# -- R5 -------------------------------------------------------------------------------------
def test_dipole_conical_motion():
    """φ̇² = (pE/I)/cos θ0 gives a cone: θ constant, azimuth at φ̇ (pE/I = 8)."""
    th0 = 0.5
    pd = math.sqrt(8.0 / math.cos(th0))
    run = rotframes.simulate("dipole-dumbbell", theta0=th0, phi_dot0=pd, steps=801)
    assert run.meta["pE_over_I"] == 8.0
    np.testing.assert_allclose(np.arccos(run.R[:, 2, 2]), th0, atol=1e-9)
    az = np.unwrap(np.arctan2(run.R[:, 2, 1], run.R[:, 2, 0]))
    np.testing.assert_allclose(np.diff(az) / np.diff(run.t), pd, rtol=1e-9)


def test_dipole_small_oscillations_at_sqrt_pE_over_I():
    run = rotframes.simulate("dipole-dumbbell", theta0=0.01, phi_dot0=0.0, t_end=12.0,
                             steps=4001)
    y = run.R[:, 2, 1]  # e'3 = (0, −sin θ, cos θ) in the plane x = 0
    i = np.flatnonzero(np.diff(np.sign(y)) != 0)
    tz = run.t[i] - y[i] * (run.t[i + 1] - run.t[i]) / (y[i + 1] - y[i])
    period = 2 * np.mean(np.diff(tz))
    np.testing.assert_allclose(period, 2 * math.pi / math.sqrt(8.0), rtol=1e-4)


def test_dipole_against_spherical_pendulum_and_invariants():
    """e'3 = û obeys ü = (pE/I)(Ê − (u·Ê)u) − |u̇|² u (R5); E_tot and L·Ê conserved."""
    run = rotframes.simulate("dipole-dumbbell")
    u, w = run.R[:, 2, :], run["omega"]
    y0 = np.concatenate([u[0], np.cross(w[0], u[0])])

    def rhs(_t, y):
        uu, ud = y[:3], y[3:]
        return np.concatenate([ud, 8.0 * (np.array([0, 0, 1.0]) - uu[2] * uu) - ud @ ud * uu])

    ref = solve_ivp(rhs, (0, run.t[-1]), y0, method="LSODA", t_eval=run.t, rtol=1e-12,
                    atol=1e-14)
    np.testing.assert_allclose(u, ref.y[:3].T, atol=1e-7)
    I = 0.125
    energy = 0.5 * I * np.sum(w * w, 1) - 1.0 * 0.5 * 2.0 * u[:, 2]
    np.testing.assert_allclose(energy, energy[0], atol=1e-10)
    Lz = I * w[:, 2]
    np.testing.assert_allclose(Lz, Lz[0], atol=1e-11)
    np.testing.assert_allclose(run.in_Sp("omega")[:, 2], 0.0, atol=1e-14)


# -- R6 -------------------------------------------------------------------------------------
def test_larmor_rotor_precesses_at_minus_gamma_B():
    """γ = 0.5, B = 2ẑ, L0 = (1, 0, 1): L(10) = Rz(−10) L0 = (−0.839072, 0.544021, 1)."""
    run = rotframes.simulate("larmor", mode="rotor", gamma=0.5, B=2.0, t_end=10.0, steps=1001)
    np.testing.assert_allclose(run["L"][-1], [-0.839072, 0.544021, 1.0], atol=1e-6)
    # ∂S L = γ L × B at every sample
    np.testing.assert_allclose(run["omega_dot"], 0.5 * np.cross(run["L"], [0, 0, 2.0]),
                               atol=1e-14)


def test_larmor_charge_against_direct_integration_and_modes():
    """m r̈ = −m ω0² r + q ṙ×B integrated in S; modes √(ω0² + ω_L²) ± |ω_L| = 1.2198, 0.8198."""
    run = rotframes.simulate("larmor", t_end=20.0, steps=2001)
    B = np.array([0.0, 0.0, 0.4])

    def rhs(_t, y):
        return np.concatenate([y[3:], -y[:3] + np.cross(y[3:], B)])

    ref = solve_ivp(rhs, (0, 20.0), [1.0, 0, 0.3, 0, 0.5, 0.1], method="LSODA", t_eval=run.t,
                    rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(run["r"], ref.y[:3].T, atol=1e-8)
    np.testing.assert_allclose(run["v_S"], ref.y[3:].T, atol=1e-8)
    f_fast, f_slow = math.sqrt(1 + 0.04) + 0.2, math.sqrt(1 + 0.04) - 0.2
    assert (round(f_fast, 4), round(f_slow, 4)) == (1.2198, 0.8198)
    zeta = run["r"][:, 0] + 1j * run["r"][:, 1]
    A = np.stack([np.exp(-1j * f_fast * run.t), np.exp(1j * f_slow * run.t)], axis=1)
    coef = np.linalg.lstsq(A, zeta, rcond=None)[0]
    np.testing.assert_allclose(A @ coef, zeta, atol=1e-12)
    # F = m a in S; Larmor: m a' = F_central + m ω_L×(ω_L×r) in S' (Coriolis cancels qv×B)
    F = -run["r"] + np.cross(run["v_S"], B)
    np.testing.assert_allclose(run["F"], F, atol=1e-15)
    np.testing.assert_allclose(run["a_SS"], F, atol=1e-13)
    wL = np.array([0.0, 0.0, -0.2])
    np.testing.assert_allclose(run["ap_SpSp"], -run["r"] + np.cross(wL, np.cross(wL, run["r"])),
                               atol=1e-13)


# -- all rigid scenarios ------------------------------------------------------------------
SCENARIOS = [("rigid-rotor", {}), ("rigid-body", {}), ("heavy-top", {}), ("equinoxes", {}),
             ("dipole-dumbbell", {}), ("larmor", {}), ("larmor", {"mode": "rotor"})]


@pytest.mark.parametrize("name, params", SCENARIOS)
def test_finite_differences_match_logged_derivatives(fd, name, params):
    """d/dt of the logged S (S') components = the logged ∂S (∂S') quantity, default sampling."""
    run = rotframes.simulate(name, **params)
    checked = 0
    for vname in run.names():
        q = CATALOGUE[vname]
        for frame, dname in (("S", q.d_S), ("Sp", q.d_Sp)):
            if dname is None or dname not in run:
                continue
            x = run[vname] if frame == "S" else run.in_Sp(vname)
            dx = run[dname] if frame == "S" else run.in_Sp(dname)
            core, num = fd(run.t, x)
            scale = max(1.0, float(np.abs(dx).max()))
            np.testing.assert_allclose(num, dx[core], rtol=0, atol=1e-7 * scale,
                                       err_msg=f"d/dt {vname} in {frame} vs {dname}")
            checked += 1
    assert checked >= 15


def _by_hand(run):
    """Evaluate the declared conserved expressions here with numpy (no common evaluator)."""
    L, w, R = run["L"], run["omega"], run.R
    p = run.meta["params"]
    Lp = run.in_Sp("L")
    r, v = run["r"], run["v_S"]
    m = run.meta["mass"]
    known = {
        "0.5*dot(omega, L)": 0.5 * np.sum(w * L, 1),
        "dot(L, L)": np.sum(L * L, 1),
        "L[0]": L[:, 0], "L[1]": L[:, 1], "L[2]": L[:, 2], "Sp_L[2]": Lp[:, 2],
        "dot(omega, omega)": np.sum(w * w, 1),
        "Sp_omega[2]": run.in_Sp("omega")[:, 2], "R[2,2]": R[:, 2, 2],
    }
    if "M" in p:
        known["0.5*dot(omega, L) + M*g*r_cms*R[2,2]"] = (
            0.5 * np.sum(w * L, 1) + p["M"] * p["g"] * p["r_cms"] * R[:, 2, 2])
    if "d" in p:
        known["0.5*dot(omega, L) - q*d*E*R[2,2]"] = (
            0.5 * np.sum(w * L, 1) - p["q"] * p["d"] * p["E"] * R[:, 2, 2])
    if "omega0" in p:
        known["0.5*m*dot(v_S, v_S) + 0.5*m*omega0**2*dot(r, r)"] = (
            0.5 * m * np.sum(v * v, 1) + 0.5 * m * p["omega0"] ** 2 * np.sum(r * r, 1))
        known["L[2] + 0.5*q*B*(r[0]**2 + r[1]**2)"] = (
            L[:, 2] + 0.5 * p["q"] * p["B"] * (r[:, 0] ** 2 + r[:, 1] ** 2))
    return known


@pytest.mark.parametrize("name, params", SCENARIOS)
def test_declared_conserved_quantities_are_constant(name, params):
    run = rotframes.simulate(name, **params)
    conserved = run.meta["conserved"]
    assert conserved
    known = _by_hand(run)
    for qname, expr in conserved.items():
        assert expr in known, f"{name}: no hand evaluation of {qname} = {expr}"
        val = known[expr]
        scale = max(1.0, float(np.abs(run["L"]).max()))
        np.testing.assert_allclose(val, val[0], rtol=0, atol=1e-9 * scale, err_msg=qname)
    if name not in ("rigid-rotor", "larmor"):
        assert run.meta["integration"]["method"] == "DOP853"
    assert run.meta["special_case"] == "SC1+SC2" and run.meta["inertial"] is True


@pytest.mark.parametrize("name, params", SCENARIOS)
def test_default_runs_pass_the_checker(name, params):
    checks = pytest.importorskip("rotframes.replay.checks")
    report = checks.check_run(rotframes.simulate(name, **params))
    assert report.ok, report.table()
