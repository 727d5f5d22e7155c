"""P1-P3 against the source's numbers (App. C) and independent integrations in the test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotframes.scenarios import simulate
from tests.scenarios.test_earth import assert_conserved, assert_consistent


def _dot(a, b):
    return np.einsum("ni,ni->n", a, b)


def apex_azimuth_rate(t, r):
    """Slope of the apse-line azimuth (mod π) at the local maxima of the horizontal radius."""
    rho2 = r[:, 0] ** 2 + r[:, 1] ** 2
    i = np.flatnonzero((rho2[1:-1] > rho2[:-2]) & (rho2[1:-1] >= rho2[2:])) + 1
    az = np.unwrap(2 * (np.arctan2(r[i, 1], r[i, 0]) % np.pi)) / 2
    return np.polyfit(t[i], az, 1)[0], t[i]


def zero_crossings(t, x):
    i = np.flatnonzero(np.sign(x[1:]) != np.sign(x[:-1]))
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


# ------------------------------------------------------------------ P1
@pytest.mark.parametrize("deg, period", [(10.0, 6.295169), (90.0, 7.416299),
                                         (150.0, 11.072253)])
def test_simple_pendulum_period(deg, period, fd):
    """4K(k)/Ω with Ω = 1 (docs/scenarios.md P1): the bob is back at θ0 at rest after a period,
    and θ(t) agrees with an integration of θ̈ = −sinθ (C.4.2) done here."""
    run = simulate("simple-pendulum", theta0_deg=deg, t_end=period, steps=1201)
    th, thd = run.scalars["theta"], run.scalars["theta_dot"]
    th0 = math.radians(deg)
    assert th[0] == pytest.approx(th0, abs=1e-13)
    assert th[-1] == pytest.approx(th0, abs=1e-11)
    assert abs(thd[-1]) < 1e-5 * th0  # the quoted 7 digits pin the period to ~1e-6
    assert run.meta["period"] == pytest.approx(period, abs=1e-6)
    half = zero_crossings(run.t, thd)  # θ̇ = 0 at t = T/2 (θ = −θ0)
    assert half[len(half) // 2] == pytest.approx(period / 2, abs=1e-6)
    sol = solve_ivp(lambda _t, y: [y[1], -math.sin(y[0])], (0, period), [th0, 0.0],
                    method="LSODA", rtol=1e-12, atol=1e-13, t_eval=run.t)
    assert np.abs(sol.y[0] - th).max() < 5e-9
    r = run["r"]
    np.testing.assert_allclose(r[:, 0], np.sin(sol.y[0]), atol=5e-9)
    np.testing.assert_allclose(r[:, 2], np.cos(sol.y[0]), atol=5e-9)
    assert_consistent(run, fd)
    v = run["v_S"]
    assert_conserved(run, {"energy": (0.5 * _dot(v, v) + 1.0 - r[:, 2], 1.0),
                           "rod": (np.linalg.norm(r, axis=1), 1.0)}, 2e-15)


def test_simple_pendulum_from_the_bottom(fd):
    """(C.4.20): θ(0) = 0, θ̇(0) = 2Ω sin(θ0/2), θ_max = θ0; tension T = m(lθ̇² + g cosθ)."""
    run = simulate("simple-pendulum", theta0_deg=120.0, start="bottom", l=2.0, g=9.8,
                   mass=3.0, steps=2001)
    Om = math.sqrt(9.8 / 2.0)
    th, thd = run.scalars["theta"], run.scalars["theta_dot"]
    assert th[0] == 0.0 and thd[0] == pytest.approx(2 * Om * math.sin(math.radians(60)))
    assert th.max() == pytest.approx(math.radians(120.0), abs=1e-5)
    assert_consistent(run, fd)
    # tension along −r̂ is the part of F not from gravity
    rhat = run["r"] / 2.0
    T_log = run.scalars["tension"]
    np.testing.assert_allclose(-_dot(run["F"] - 3.0 * 9.8 * np.array([0, 0, 1.0]), rhat),
                               T_log, atol=1e-12)


# ------------------------------------------------------------------ P2
def test_conical_pendulum(fd):
    """(C.5.20): φ̇² = (g/l)/cosθ0; g/l = 9.8, θ0 = 0.5: φ̇ = 3.341712, T/mg = 1.139494."""
    run = simulate("spherical-pendulum", mode="conical", theta0=0.5, g=9.8, l=1.0,
                   t_end=6.0, steps=1201)
    assert np.abs(run.scalars["theta"] - 0.5).max() < 1e-9
    assert np.abs(run.scalars["phi_dot"] - 3.341712).max() < 1e-6
    assert np.abs(run.scalars["tension"] / 9.8 - 1.139494).max() < 1e-6
    assert_consistent(run, fd)


def test_kicked_orbit_tension_goes_negative(fd):
    """(C.5.39) with g/l = 1: θ_max = 2.262 and T < 0 on three spans in 12 s."""
    run = simulate("spherical-pendulum")  # the defaults are (C.5.39)
    assert run.scalars["theta"].max() == pytest.approx(2.262, abs=1e-3)
    neg = run.scalars["tension"] < 0
    edges = run.t[np.flatnonzero(np.diff(neg.astype(int)))]
    assert len(edges) == 6
    np.testing.assert_allclose(edges, [1.27, 2.70, 5.76, 7.19, 10.26, 11.69], atol=0.01)
    assert_consistent(run, fd)
    r, v, L = run["r"], run["v_S"], run["L"]
    assert_conserved(run, {"energy": (0.5 * _dot(v, v) - r[:, 2], 2.0),
                           "L_z": (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0], 2.0),
                           "rod": (np.linalg.norm(r, axis=1), 1.0)}, 1e-10)
    np.testing.assert_allclose(L[:, 2], r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0], atol=1e-14)


def test_airy_precession_small_ellipse():
    """(C.5.30): ω_airy/ω_swing = (3/8) a b/l²; a = 0.1, b = 0.02 → 7.5e-4."""
    th0 = math.asin(0.1)
    run = simulate("spherical-pendulum", theta0=th0, theta_dot0=0.0, phi_dot0=0.2,
                   g=1.0, l=1.0, t_end=120.0, steps=12001)
    rate, apex_t = apex_azimuth_rate(run.t, run["r"])
    w_swing = math.pi / np.mean(np.diff(apex_t))  # apexes are half a swing apart
    assert rate / w_swing == pytest.approx(0.375 * 0.1 * 0.02, rel=0.01)
    assert rate > 0  # the apsides advance with the bob (φ̇ > 0)


# ------------------------------------------------------------------ P3
@pytest.fixture(scope="module")
def pantheon_hour():
    return simulate("foucault", t_end=3600.0, steps=36001)


def test_foucault_swing_period(pantheon_hour):
    """T_swing = 2π√(l/g) = 16.42 s (C.5.35); finite amplitude 1 m raises it by θ0²/16."""
    run = pantheon_hour
    tc = zero_crossings(run.t[:3000], run.in_Sp("rp")[:3000, 0])
    period = 2 * (tc[-1] - tc[0]) / (len(tc) - 1)
    assert round(period, 2) == 16.42
    th0 = math.asin(1 / 67)
    assert period == pytest.approx(2 * math.pi * math.sqrt(67 / 9.81) * (1 + th0 ** 2 / 16),
                                   rel=2e-5)


def test_foucault_rate_pantheon(pantheon_hour):
    """The swing plane turns at ω cosβ = 5.4906e-5 rad/s (C.5.33, C.5.36), clockwise from
    above: the azimuth from N toward E increases; within 0.1 % over an hour."""
    rate, _ = apex_azimuth_rate(pantheon_hour.t, pantheon_hour.in_Sp("rp"))
    assert rate == pytest.approx(5.49062e-5, rel=1e-3)
    beta = math.radians(90 - 48.8468)
    assert rate == pytest.approx(2 * math.pi / (23.9344699 * 3600) * math.cos(beta), rel=1e-3)
    assert 2 * math.pi / rate / 3600 == pytest.approx(31.787, rel=1e-3)


def test_foucault_earth_consistent(fd):
    run = simulate("foucault", vy0=0.05, t_end=100.0, steps=1001)  # six swings, finely sampled
    assert_consistent(run, fd)
    rp, vp = run.in_Sp("rp"), run["vp_Sp"]
    assert_conserved(run, {"energy": (28 * (0.5 * _dot(vp, vp) - 9.81 * rp[:, 2]), 2e4),
                           "rod": (np.linalg.norm(rp, axis=1), 67.0)}, 1e-12)
    assert run.meta["force_physical"] is False and "C.6.6" in run.meta["force_model"]


def _inertial_spherical(run, g=9.81, l=67.0):
    """The ω = 0 spherical pendulum (C.5.1) in angles, integrated here from run's S data."""
    r0, v0 = run["r"][0], run["v_S"][0]
    th0 = math.acos(r0[2] / l)
    ph0 = math.atan2(r0[1], r0[0])
    thd0 = -v0[2] / (l * math.sin(th0))
    phd0 = (r0[0] * v0[1] - r0[1] * v0[0]) / (r0[0] ** 2 + r0[1] ** 2)

    def f(_t, y):
        th, ph, thd, phd = y
        return [thd, phd, math.sin(th) * math.cos(th) * phd ** 2 - g / l * math.sin(th),
                -2 * thd * phd * math.cos(th) / math.sin(th)]

    sol = solve_ivp(f, (0, run.t[-1]), [th0, ph0, thd0, phd0], method="LSODA", rtol=1e-13,
                    atol=1e-15, t_eval=run.t)
    th, ph = sol.y[0], sol.y[1]
    return l * np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], 1)


@pytest.mark.parametrize("vy0", [0.0, -0.1, 0.1])
def test_platform_with_centrifugal_is_a_still_pendulum_in_S(vy0, fd):
    """include_rprime_centrifugal=true: seen from S the bob is an ω = 0 spherical pendulum."""
    run = simulate("foucault", platform=True, include_rprime_centrifugal=True, vy0=vy0)
    ref = _inertial_spherical(run)
    assert np.abs(ref - run["r"]).max() < 1e-9
    assert_consistent(run, fd)
    assert run.meta["force_physical"] is True
    # F = gravity + tension only: F − m g e3 is along −r
    Fr = run["F"] - 28 * 9.81 * np.array([0, 0, 1.0])
    assert np.abs(np.cross(Fr, run["r"])).max() < 1e-9 * 274 * 67
    rp, vp, w, Lp = run.in_Sp("rp"), run["vp_Sp"], run["omega"], run["Lp"]
    wr = np.cross(w, run["rp"])
    assert_conserved(run, {
        "energy": (28 * (0.5 * _dot(vp, vp) - 9.81 * rp[:, 2]) - 14 * _dot(wr, wr), 2e4),
        "rod": (np.linalg.norm(rp, axis=1), 67.0),
        "axial": (_dot(Lp, w) + 28 * _dot(wr, wr), 28 * 0.1 * 67 * 0.1),
    }, 1e-11)


def test_platform_document_model_differs_by_0p72_m(fd):
    """The document's platform runs omit −ω×(ω×r'): 0.72 m off the exact one in 90 s."""
    off = simulate("foucault", platform=True)
    on = simulate("foucault", platform=True, include_rprime_centrifugal=True)
    assert off.t[-1] == 90.3 and off.meta["params"]["omega_E"] == pytest.approx(2 * math.pi / 77)
    assert np.linalg.norm(off["r"] - on["r"], axis=1).max() == pytest.approx(0.72, abs=0.01)
    assert_consistent(off, fd)
    assert off.meta["force_physical"] is False
    rp, vp, w, Lp = off.in_Sp("rp"), off["vp_Sp"], off["omega"], off["Lp"]
    wr = np.cross(w, off["rp"])
    assert_conserved(off, {
        "energy": (28 * (0.5 * _dot(vp, vp) - 9.81 * rp[:, 2]), 2e4),
        "rod": (np.linalg.norm(rp, axis=1), 67.0),
        "axial": (_dot(Lp, w) + 28 * _dot(wr, wr), 28 * 0.1 * 67 * 0.1),
    }, 1e-11)
    # the cusps of v = 0 (C.8.11): the bob is at rest in S' at each apex on the platform
    speed = np.linalg.norm(vp, axis=1)
    assert speed.min() < 2e-3
