"""Turntable scenarios T0-T4 against the source's closed forms and numbers (§15, §8.3).

The expected values are computed here from the printed closed forms of the source, not
from the vector machinery that produced the Run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import rotframes

PARAM_SETS = [
    {"omega": 1.0, "b": 0.5},
    {"omega": 0.5, "b": 0.0},
    {"omega": 3.0, "b": 0.5, "omega_dot": 0.2, "phi0": 0.4},
    {"omega": -1.3, "b": 1.2, "omega_dot": -0.35, "phi0": -1.0},
]


def _phi(run, p):
    t = run.t
    w0, wd = p.get("omega", 1.0), p.get("omega_dot", 0.0)
    return p.get("phi0", 0.0) + w0 * t + 0.5 * wd * t * t, w0 + wd * t, wd


@pytest.mark.parametrize("p", PARAM_SETS)
@pytest.mark.parametrize("theta0", [0.0, 0.7])
def test_problem1_closed_forms(p, theta0):
    """(15.1.9) position, (15.1.12) velocity, (15.1.18) acceleration."""
    r0, V = 1.0, 0.1
    run = rotframes.simulate("turntable-ant", steps=301, theta0=theta0, r0=r0, V=V, **p)
    phi, w, wd = _phi(run, p)
    b, t = p["b"], run.t
    x = b * np.sin(phi) + (r0 - V * t) * np.cos(theta0 + phi)
    y = -b * np.cos(phi) + (r0 - V * t) * np.sin(theta0 + phi)
    vx = -V * np.cos(theta0 + phi) - w * y
    vy = -V * np.sin(theta0 + phi) + w * x
    ax = -wd * y + 2 * w * V * np.sin(theta0 + phi) - w**2 * x
    ay = wd * x - 2 * w * V * np.cos(theta0 + phi) - w**2 * y
    tol = dict(rtol=0, atol=1e-13)
    np.testing.assert_allclose(run["r"][:, 0], x, **tol)
    np.testing.assert_allclose(run["r"][:, 1], y, **tol)
    np.testing.assert_allclose(run["v_S"][:, 0], vx, **tol)
    np.testing.assert_allclose(run["v_S"][:, 1], vy, **tol)
    np.testing.assert_allclose(run["a_SS"][:, 0], ax, atol=1e-12)
    np.testing.assert_allclose(run["a_SS"][:, 1], ay, atol=1e-12)
    assert np.all(run["r"][:, 2] == 0) and np.all(run["a_SS"][:, 2] == 0)
    # L' = 0: the motion is radial in S' (15.1 checks)
    np.testing.assert_allclose(run["Lp"], 0, atol=1e-15)


@pytest.mark.parametrize("omega, expected", [(1.0, (-0.2720, 0.4195)), (0.5, (-0.4795, -0.1418)),
                                             (3.0, (-0.4940, -0.0771))])
def test_problem1_ends_at_the_S_prime_origin(omega, expected):
    """At t_max = r'0/V = 10 the ant reaches O', so r = b (the source's printed numbers)."""
    run = rotframes.simulate("turntable-ant", omega=omega, steps=11)
    assert run.t[-1] == 10.0
    assert run["r"][0].tolist() == [1.0, -0.5, 0.0]
    np.testing.assert_allclose(run["r"][-1, :2], expected, atol=5e-5)
    np.testing.assert_allclose(np.linalg.norm(run["r"][-1]), 0.5, rtol=1e-14)


def test_problem1_radial_component_identity():
    """(14.16): r̂·v = r̂·v' in Special Case #1, since r̂·(ω×r) = 0."""
    run = rotframes.simulate("turntable-ant", steps=101, theta0=0.4)
    rhat = run["r"] / np.linalg.norm(run["r"], axis=1)[:, None]
    np.testing.assert_allclose(np.sum(rhat * run["v_S"], 1), np.sum(rhat * run["vp_Sp"], 1),
                               atol=1e-15)


@pytest.mark.parametrize("p", PARAM_SETS)
@pytest.mark.parametrize("Omega", [6.0, -3.0])
def test_problem2_closed_forms(p, Omega):
    """(15.2.10), (15.2.8b), (15.2.12), (15.2.14)."""
    r0, V = 2.0, 0.4
    run = rotframes.simulate("turntable-spiral", steps=401, Omega=Omega, r0=r0, V=V, **p)
    phi, w, wd = _phi(run, p)
    b, t = p["b"], run.t
    rho, ang = r0 - V * t, phi + Omega * t
    x = b * np.sin(phi) + rho * np.cos(ang)
    y = -b * np.cos(phi) + rho * np.sin(ang)
    vpx = -V * np.cos(ang) - Omega * rho * np.sin(ang)
    vpy = -V * np.sin(ang) + Omega * rho * np.cos(ang)
    vx = -V * np.cos(ang) - (w + Omega) * rho * np.sin(ang) + w * b * np.cos(phi)
    vy = -V * np.sin(ang) + (w + Omega) * rho * np.cos(ang) + w * b * np.sin(phi)
    W2 = Omega**2
    ax = 2 * Omega * V * np.sin(ang) - W2 * rho * np.cos(ang) - wd * y - w**2 * x - 2 * w * vpy
    ay = -2 * Omega * V * np.cos(ang) - W2 * rho * np.sin(ang) + wd * x - w**2 * y + 2 * w * vpx
    np.testing.assert_allclose(run["r"][:, :2], np.c_[x, y], rtol=0, atol=1e-13)
    np.testing.assert_allclose(run["vp_Sp"][:, :2], np.c_[vpx, vpy], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run["v_S"][:, :2], np.c_[vx, vy], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run["a_SS"][:, :2], np.c_[ax, ay], rtol=0, atol=1e-11)
    # L'_z = m (r'0 − Vt)² Ω
    np.testing.assert_allclose(run.in_Sp("Lp")[:, 2], rho**2 * Omega, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("Omega, turns", [(3.5, 2), (-7.0, 1), (25.1, 10)])
def test_problem2_rosettes_close(Omega, turns):
    """V = 0 (15.2.19): the S path closes after `turns` turntable turns, not before."""
    t_close = 2 * math.pi * turns
    run = rotframes.simulate("turntable-spiral", V=0.0, r0=0.7, b=3.0, Omega=Omega,
                             t_end=t_close, steps=2001)
    np.testing.assert_allclose(run["r"][-1], run["r"][0], atol=1e-12)
    if turns > 1:
        half = rotframes.simulate("turntable-spiral", V=0.0, r0=0.7, b=3.0, Omega=Omega,
                                  t_end=t_close / 2, steps=3)
        assert np.linalg.norm(half["r"][-1] - half["r"][0]) > 0.1
    # the S' origin's circle has radius b, the envelope b + r'0
    radius = np.linalg.norm(run["r"], axis=1)
    assert radius.max() <= 3.7 + 1e-12 and radius.min() >= 2.3 - 1e-12


@pytest.mark.parametrize("p", PARAM_SETS)
@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 4])
def test_problem3_closed_forms(p, theta):
    """(15.3.6), (15.3.7) and the completed a' of T3."""
    x0, y0, V = -0.5, 0.2, 0.35
    run = rotframes.simulate("turntable-flying-ant", steps=301, x0=x0, y0=y0, V=V,
                             theta=theta, t_end=4.0, **p)
    phi, w, wd = _phi(run, p)
    b, t = p["b"], run.t
    xp = V * t * np.cos(theta - phi) + x0 * np.cos(phi) + y0 * np.sin(phi)
    yp = V * t * np.sin(theta - phi) - x0 * np.sin(phi) + y0 * np.cos(phi) + b
    vxp = V * np.cos(theta - phi) + w * (yp - b)
    vyp = V * np.sin(theta - phi) - w * xp
    axp = 2 * w * V * np.sin(theta - phi) - w**2 * xp + wd * (yp - b)
    ayp = -2 * w * V * np.cos(theta - phi) - w**2 * (yp - b) - wd * xp
    np.testing.assert_allclose(run.in_Sp("rp")[:, :2], np.c_[xp, yp], rtol=0, atol=1e-13)
    np.testing.assert_allclose(run.in_Sp("vp_Sp")[:, :2], np.c_[vxp, vyp], rtol=0, atol=1e-13)
    np.testing.assert_allclose(run.in_Sp("ap_SpSp")[:, :2], np.c_[axp, ayp], rtol=0, atol=1e-12)
    # a free particle: L = m r0 × V n̂ is constant in S, and F = 0 is logged
    L0 = x0 * V * math.sin(theta) - y0 * V * math.cos(theta)
    np.testing.assert_allclose(run["L"][:, 2], L0, rtol=0, atol=1e-13)
    assert np.all(run["F"] == 0)


@pytest.mark.parametrize("V", [0.85, 0.3, 0.061])
def test_problem3_reaches_the_unit_circle(V):
    """Flying north from (−1/2, 0): |r| = 1 at t = √3/(2V) (the source's T ≈ 1.03, 2.9, 14)."""
    run = rotframes.simulate("turntable-flying-ant", V=V, steps=51)
    np.testing.assert_allclose(run.t[-1], math.sqrt(3) / (2 * V), rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(run["r"][-1]), 1.0, rtol=1e-14)
    # at t = 0 the apparent tangential velocity ω×r0 has magnitude 0.5
    np.testing.assert_allclose(np.linalg.norm(run["v_S"][0] - run.in_Sp("vp_Sp")[0]), 0.5,
                               rtol=1e-14)


@pytest.mark.parametrize("puck", ["black", "red", "orange", "blue"])
@pytest.mark.parametrize("Vp", [5.0, 0.5])
def test_problem4_projectiles_15_4_9(puck, Vp):
    """(15.4.9) with the S launch data of §15.4 (v_t = aω)."""
    a, w = 1.0, 1.0
    vt = a * w
    V, theta = {
        "black": (Vp + vt, math.pi / 2),
        "red": (abs(Vp - vt), -math.pi / 2 * math.copysign(1.0, Vp - vt)),
        "orange": (math.hypot(Vp, vt), math.pi - math.atan(vt / Vp)),
        "blue": (math.hypot(Vp, vt), math.atan(vt / Vp)),
    }[puck]
    run = rotframes.simulate("turntable-projectiles", puck=puck, Vp=Vp, steps=201)
    t = run.t
    xp = V * t * np.cos(theta - w * t) + a * np.cos(w * t)
    yp = V * t * np.sin(theta - w * t) - a * np.sin(w * t)
    np.testing.assert_allclose(run.in_Sp("rp")[:, :2], np.c_[xp, yp], rtol=0, atol=1e-12)
    speed0 = np.linalg.norm(run.in_Sp("vp_Sp")[0])
    np.testing.assert_allclose(speed0, Vp, rtol=1e-14)


def test_problem4_red_puck_at_rest_in_S_when_launch_cancels_rim_speed():
    run = rotframes.simulate("turntable-projectiles", puck="red", Vp=1.0, steps=11)
    np.testing.assert_allclose(run["v_S"], 0, atol=1e-15)


def test_rest_particle_fictitious_force_on_the_long_vector():
    """T0, (8.2.4): a = ω̇×r + ω×(ω×r) on the long vector r; v' = a' = 0; |r| constant."""
    run = rotframes.simulate("turntable-rest", steps=101, omega=1.3, b=0.5, x0=1.0, y0=0.3)
    r = run["r"]
    w = 1.3
    np.testing.assert_allclose(run["a_SS"][:, :2], -w**2 * r[:, :2], atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), np.linalg.norm(r[0]), rtol=1e-14)
    assert np.all(run["vp_Sp"] == 0) and np.all(run["ap_SpSp"] == 0)
    acc = rotframes.simulate("turntable-rest", steps=101, omega=1.0, omega_dot=0.5)
    rr, wv = acc["r"], acc["omega"][:, 2]
    np.testing.assert_allclose(acc["a_SS"][:, 0], -0.5 * rr[:, 1] - wv**2 * rr[:, 0], atol=1e-13)
    np.testing.assert_allclose(acc["a_SS"][:, 1], 0.5 * rr[:, 0] - wv**2 * rr[:, 1], atol=1e-13)
