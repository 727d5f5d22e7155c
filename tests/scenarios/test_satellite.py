"""E2, D1, D2 against §8.6, App. D and the reconstructed App. F (docs/scenarios.md)."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotframes.scenarios import simulate
from tests.scenarios.test_earth import assert_conserved, assert_consistent

GM = 3.986004418e14
B0 = 6571e3
OMEGA0 = math.sqrt(GM / B0 ** 3)  # 1.185282e-3 rad/s (8.6.7)
ORBIT = 2 * math.pi / OMEGA0


def _dot(a, b):
    return np.einsum("ni,ni->n", a, b)


def zero_crossings(t, x):
    i = np.flatnonzero(np.sign(x[1:]) != np.sign(x[:-1]))
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


# ------------------------------------------------------------------ E2
def test_orbit_rate():
    assert OMEGA0 == pytest.approx(1.185282e-3, rel=1e-6)
    assert ORBIT / 60 == pytest.approx(88.35, abs=0.01)


@pytest.mark.parametrize("dr, T", [(5.0, 2.10734e-3), (500.0, 0.210734), (25e3, 10.5367)])
def test_tether_tension(dr, T, fd):
    """T = f(r1) = −f(r2) ≈ 3mω²Δr (§8.6), m = 100 kg at r0 = 6571 km."""
    run = simulate("tethered-pair", dr=dr, steps=301)
    tension = run.scalars["tension"]
    assert tension[0] == pytest.approx(T, rel=5e-5 if dr < 1e4 else 2e-4)
    assert tension[0] == pytest.approx(3 * 100 * OMEGA0 ** 2 * dr, rel=1e-5 if dr < 1e4
                                       else 2e-4)
    # exact rigid-pair ω: the two ends need the same tension
    assert run.scalars["f1"][0] == pytest.approx(-run.scalars["f2"][0], rel=1e-10)
    assert_consistent(run, fd)
    r, v = run["r"], run["v_S"]
    w = run.meta["omega"]
    np.testing.assert_allclose(run["a_SS"], -w ** 2 * r, atol=1e-15 * w ** 2 * B0)
    assert_conserved(run, {"L_x": (100 * np.cross(r, v)[:, 0], 100 * B0 ** 2 * w),
                           "radius": (np.linalg.norm(r, axis=1), B0),
                           "speed": (np.linalg.norm(v, axis=1), B0 * w)}, 1e-13)


@pytest.mark.parametrize("particle", ["outer", "inner"])
def test_tether_point_orbit_rate(particle, fd):
    """With ω² = GM/r0³ (8.6.7) at Δr = 25 km: f(r1) = 10.4968 N, −f(r2) = 10.5770 N."""
    run = simulate("tethered-pair", dr=25e3, omega_model="point", particle=particle,
                   steps=301)
    assert run.scalars["f1"][0] == pytest.approx(10.4968, abs=1e-4)
    assert -run.scalars["f2"][0] == pytest.approx(10.5770, abs=1e-4)
    assert run.meta["force_physical"] is False
    assert_consistent(run, fd)
    rp = run.in_Sp("rp")
    assert np.abs(rp - [0, 0, 25e3 if particle == "outer" else -25e3]).max() < 1e-9


# ------------------------------------------------------------------ D1
def _cog_mp(b, r1, r2, m1, m2, th):
    """(D.2.4), (D.2.18), (D.2.21) evaluated with 50 digits here."""
    mpmath.mp.dps = 50
    b, r1, r2, m1, m2, th = (mpmath.mpf(x) for x in (b, r1, r2, m1, m2, th))
    M = m1 + m2
    mu1, mu2 = m1 / M, m2 / M
    R1 = mpmath.sqrt(r1 ** 2 + b ** 2 + 2 * r1 * b * mpmath.cos(th))
    R2 = mpmath.sqrt(r2 ** 2 + b ** 2 - 2 * r2 * b * mpmath.cos(th))
    X = ((mu1 / R1 ** 2) ** 2 + (mu2 / R2 ** 2) ** 2 + 2 * (mu1 / R1 ** 3) * (mu2 / R2 ** 3)
         * (b ** 2 + b * (r1 - r2) * mpmath.cos(th) - r1 * r2))
    rcog = X ** mpmath.mpf(-0.25)
    tan_delta = -(m1 * r1 * mpmath.sin(th)) * (R2 ** 3 - R1 ** 3) / (
        b * (m1 * R2 ** 3 + m2 * R1 ** 3) + m1 * r1 * mpmath.cos(th) * (R2 ** 3 - R1 ** 3))
    return float(rcog - b), float(mpmath.atan(tan_delta))


@pytest.mark.parametrize("s, offset", [(10.0, 2.853e-6), (1e3, 2.853e-2), (50e3, 71.34)])
def test_cog_offsets(s, offset, fd):
    """(D.3.16): horizontal equal-mass dumbbell, r_cog − b = (3/16)(s/b)² b."""
    run = simulate("dumbbell-cog", s=s, steps=201)
    dr = run.scalars["dr_cog"]
    assert float(f"{dr[0]:.4g}") == offset
    assert dr[0] == pytest.approx(3 / 16 * s ** 2 / B0, rel=1e-4)
    assert np.abs(run.scalars["delta"]).max() < 1e-15
    assert_consistent(run, fd)
    rp = run.in_Sp("rp")
    assert_conserved(run, {"marker_radius": (np.linalg.norm(rp, axis=1), s / 2),
                           "x_normal": (rp[:, 0], s / 2),
                           "r_cog": (run.scalars["r_cog"], B0),
                           "delta": (run.scalars["delta"], 1.0)}, 1e-15)


@pytest.mark.parametrize("m2, th", [(100.0, 0.0), (100.0, 0.3), (50.0, 1.0), (300.0, 2.5),
                                    (100.0, math.acos(1 / math.sqrt(3)))])
def test_cog_against_D2_21_high_precision(m2, th):
    """r_cog (D.2.21) and δ (D.2.18) at 50 digits; θ = 54.7356° has no ε² offset."""
    s = 1e3
    run = simulate("dumbbell-cog", s=s, m2=m2, theta0=th, steps=11)
    r1 = s * m2 / (100.0 + m2)
    d_ref, delta_ref = _cog_mp(B0, r1, s - r1, 100.0, m2, th)
    assert run.scalars["dr_cog"][0] == pytest.approx(d_ref, rel=1e-7, abs=1e-12)
    assert run.scalars["delta"][0] == pytest.approx(delta_ref, rel=1e-7, abs=1e-22)
    if th == 0.0:  # vertical: (D.4.7) b(1 − ε²)/√(1 + ε²) for equal masses, cog nearer Earth
        eps = r1 / B0
        assert run.scalars["dr_cog"][0] == pytest.approx(
            B0 * ((1 - eps ** 2) / math.sqrt(1 + eps ** 2) - 1), rel=1e-7)
        assert run.scalars["dr_cog"][0] < 0


def test_cog_inertially_fixed_dumbbell(fd):
    """attitude=inertial: θ = θ0 + ωt; the marker is fixed in S relative to the cms."""
    run = simulate("dumbbell-cog", attitude="inertial", theta0=0.3)
    rel = run["r"] - run["b"]
    assert np.abs(rel - rel[0]).max() < 1e-9
    assert_consistent(run, fd)
    dr = run.scalars["dr_cog"]
    assert dr.max() == pytest.approx(3 / 16 * 1e6 / B0, rel=1e-3)  # horizontal
    assert dr.min() == pytest.approx(-3 / 8 * 1e6 / B0, rel=1e-3)  # vertical


# ------------------------------------------------------------------ D2
@pytest.mark.parametrize("mode, key, ratio", [("in-plane", "pitch", math.sqrt(3)),
                                              ("out-of-plane", "roll", 2.0)])
def test_libration_frequencies(mode, key, ratio, fd):
    """In-plane √3 ω, out-of-plane 2 ω (App. F [RECON]); θ0 = 0.05 lowers the in-plane
    one by (2θ0)²/16 (the pendulum in 2θ of θ̈ = −(3/2)ω² sin 2θ)."""
    run = simulate("dumbbell-satellite", mode=mode, theta0=0.05, t_end=4 * ORBIT, steps=2001)
    tc = zero_crossings(run.t, run.scalars[key])
    w = 2 * math.pi / (2 * (tc[-1] - tc[0]) / (len(tc) - 1))
    assert w / OMEGA0 == pytest.approx(ratio, rel=1e-3)
    if mode == "in-plane":
        assert w / OMEGA0 == pytest.approx(math.sqrt(3) * (1 - 0.1 ** 2 / 16), rel=1e-4)
        assert round(w / OMEGA0, 4) == 1.7310  # docs/scenarios.md: measured 1.7309-1.7310
    assert_consistent(run, fd)
    _assert_d2_conserved(run)


def _assert_d2_conserved(run):
    m1, m2 = 100.0, run.meta["params"]["m2"]
    M = m1 + m2
    rp, vp, w = run["rp"], run["vp_Sp"], run["omega"]
    rho, rho_d = rp * M / m2, vp * M / m2
    wr = np.cross(w, rho)
    r1 = run["r"]
    r2 = run["b"] - rho * m1 / M
    kin = 0.5 * m1 * m2 / M * (_dot(rho_d, rho_d) - _dot(wr, wr))
    J = kin - GM * m1 / np.linalg.norm(r1, axis=1) - GM * m2 / np.linalg.norm(r2, axis=1)
    # J ~ GM M/b0 ~ 1.2e10 J: float64 holds it to ~1e-6 J, so its drift is rounding only
    assert_conserved(run, {"jacobi": (J, GM * M / B0),
                           "marker_radius": (np.linalg.norm(rp, axis=1), 500.0, 1e-12)},
                     2e-15)
    # the same integral with the constant −GM M/b0 removed without cancellation (S' comps)
    rho_Sp = run.in_Sp("rp") * M / m2
    pot = 0.0
    for mi, di in ((m1, rho_Sp * m2 / M), (m2, -rho_Sp * m1 / M)):
        x = (2 * B0 * di[:, 2] + _dot(di, di)) / B0 ** 2
        pot = pot - GM * mi / B0 * np.expm1(-0.5 * np.log1p(x))
    J_rel = kin + pot
    swing = np.abs(kin - kin[0]).max()
    assert swing > 1e-3
    assert np.abs(J_rel - J_rel[0]).max() < 1e-9 * swing


def test_radial_rest_tension_and_stability(fd):
    """The radial state is at rest with T = 3μω²s = 0.2107340 N; horizontal is unstable."""
    run = simulate("dumbbell-satellite", theta0=0.0)
    assert np.abs(run.scalars["tension"] - 0.2107340).max() < 5e-7
    assert np.abs(run.scalars["theta"]).max() < 1e-9
    assert_consistent(run, fd)
    tilt = simulate("dumbbell-satellite", theta0=math.pi / 2 - 1e-3, t_end=ORBIT)
    assert np.abs(tilt.scalars["pitch"] - tilt.scalars["pitch"][0]).max() > 0.5


@pytest.mark.parametrize("factor, tumbles", [(0.99, False), (1.01, True)])
def test_in_plane_separatrix(factor, tumbles):
    """From vertical, θ̇(0) = √3 ω is the separatrix (θ̈ = −(3/2)ω² sin 2θ)."""
    run = simulate("dumbbell-satellite", theta0=0.0, theta_dot0=factor * math.sqrt(3) * OMEGA0,
                   t_end=2 * ORBIT, steps=801)
    assert bool(run.scalars["theta"].max() > math.pi / 2) is tumbles


def test_libration_against_tidal_pendulum():
    """The integrated pitch against θ̈ = −(3/2)ω² sin 2θ integrated here (far field)."""
    run = simulate("dumbbell-satellite", theta0=0.3, t_end=ORBIT, steps=401)
    sol = solve_ivp(lambda _t, y: [y[1], -1.5 * OMEGA0 ** 2 * math.sin(2 * y[0])],
                    (0, ORBIT), [0.3, 0.0], rtol=1e-12, atol=1e-14, t_eval=run.t,
                    method="LSODA")
    # exact gravity differs from the tidal limit by O(s/b) ~ 1.5e-4
    assert np.abs(sol.y[0] - run.scalars["pitch"]).max() < 2e-3 * 0.3
    assert run.meta["force_physical"] is False
    assert run.scalars["cms_accel_defect"].max() < 1e-8 * 9.3 * 10
