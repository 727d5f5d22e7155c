"""euler-angles (H1) and flying-camera (G0): ω from the angle rates against the attitude.

(H.4.4) gives ω in S components and (H.4.7) in S' components from the angle rates; here
they are compared with ω from the attitude, ``Ṙ Rᵀ = −[ω']×`` (kinematics.omega_from_attitude),
where Ṙ is the exact sympy derivative of ``R = Rz(−ψ)Rx(−θ)Rz(−φ)`` (H.3.9), and with an
8th-order finite difference of the logged R.  Every logged S and S' component history is
differentiated numerically and compared with the logged ∂S / ∂S' quantity.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy

import rotframes
from rotframes.kinematics import omega_from_attitude, skew
from rotframes.schemas.catalogue import CATALOGUE


def _h1_R_and_Rdot(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R (H.3.9) of the App. H test drive and its exact derivative, from sympy."""
    s = sympy.Symbol("t")
    phi = 0.3 + 0.7 * s + 0.2 * s**2
    theta = 0.5 + 0.3 * sympy.sin(2 * s)
    psi = -0.4 * s + 0.1 * s**3

    def rz(a):
        return sympy.Matrix([[sympy.cos(a), -sympy.sin(a), 0], [sympy.sin(a), sympy.cos(a), 0],
                             [0, 0, 1]])

    def rx(a):
        return sympy.Matrix([[1, 0, 0], [0, sympy.cos(a), -sympy.sin(a)],
                             [0, sympy.sin(a), sympy.cos(a)]])

    R = rz(-psi) * rx(-theta) * rz(-phi)
    f, fd = sympy.lambdify(s, R, "numpy"), sympy.lambdify(s, R.diff(s), "numpy")
    return (np.array([np.array(f(x), dtype=float) for x in t]),
            np.array([np.array(fd(x), dtype=float) for x in t]))


@pytest.mark.parametrize("name", ["euler-angles", "flying-camera"])
def test_omega_from_angle_rates_equals_omega_from_attitude(name):
    """(H.4.4) and (H.4.7) against Ṙ Rᵀ = −[ω']× with the exact Ṙ."""
    run = rotframes.simulate(name, steps=61)
    R, R_dot = _h1_R_and_Rdot(run.t)
    np.testing.assert_allclose(run.R, R, rtol=0, atol=1e-14)
    w_S, w_Sp = omega_from_attitude(R, R_dot)
    np.testing.assert_allclose(run["omega"], w_S, rtol=0, atol=1e-13)
    np.testing.assert_allclose(run.in_Sp("omega"), w_Sp, rtol=0, atol=1e-13)


def test_omega_from_angle_rates_S_prime_components_H47():
    """(H.4.7) written out from the logged angles and rates = R (ω) with ω from (H.4.4)."""
    run = rotframes.simulate("euler-angles", steps=101)
    s = run.scalars
    th, ps, dphi, dth, dps = s["theta"], s["psi"], s["phi_dot"], s["theta_dot"], s["psi_dot"]
    w_Sp = np.stack([dphi * np.sin(th) * np.sin(ps) + dth * np.cos(ps),
                     dphi * np.sin(th) * np.cos(ps) - dth * np.sin(ps),
                     dphi * np.cos(th) + dps], axis=1)
    np.testing.assert_allclose(run.in_Sp("omega"), w_Sp, rtol=0, atol=1e-14)
    # the logged angles are the test drive's
    np.testing.assert_allclose(s["phi"], 0.3 + 0.7 * run.t + 0.2 * run.t**2, atol=1e-15)


def test_omega_from_numerically_differentiated_attitude(fd):
    run = rotframes.simulate("flying-camera", steps=601)
    core, R_dot = fd(run.t, run.R)
    w_S, _ = omega_from_attitude(run.R[core], R_dot)
    np.testing.assert_allclose(w_S, run["omega"][core], rtol=0, atol=1e-9)
    # Ṙ Rᵀ = −[ω']×
    lhs = np.einsum("nij,nkj->nik", R_dot, run.R[core])
    np.testing.assert_allclose(lhs, -skew(run.in_Sp("omega")[core]), atol=1e-9)


def assert_derivatives(run, fd, rtol):
    """d/dt of logged S (S') components = logged ∂S (∂S') quantity, for every pair."""
    checked = 0
    for name in run.names():
        q = CATALOGUE[name]
        for frame, dname in (("S", q.d_S), ("Sp", q.d_Sp)):
            if dname is None or dname not in run:
                continue
            x = run[name] if frame == "S" else run.in_Sp(name)
            dx = run[dname] if frame == "S" else run.in_Sp(dname)
            core, num = fd(run.t, x)
            scale = max(1.0, float(np.abs(dx).max()))
            np.testing.assert_allclose(num, dx[core], rtol=0, atol=rtol * scale,
                                       err_msg=f"d/dt {name} in {frame} vs {dname}")
            checked += 1
    assert checked >= 15
    return checked


@pytest.mark.parametrize("name, params", [("euler-angles", {}),
                                          ("euler-angles", {"fixed": True}),
                                          ("flying-camera", {}), ("custom", {})])
def test_finite_differences_match_logged_derivatives(fd, name, params):
    run = rotframes.simulate(name, steps=601, **params)
    assert_derivatives(run, fd, 1e-9)


def test_fixed_marker_has_zero_natural_S_prime_motion():
    run = rotframes.simulate("euler-angles", fixed=True, xp=0.2, yp=-1.0, zp=0.4, steps=51)
    np.testing.assert_allclose(run.in_Sp("rp"), np.tile([0.2, -1.0, 0.4], (51, 1)), atol=1e-15)
    assert np.all(run["vp_Sp"] == 0) and np.all(run["ap_SpSp"] == 0)


def test_default_runs_pass_the_checker():
    checks = pytest.importorskip("rotframes.replay.checks")
    for name in ("euler-angles", "flying-camera", "custom"):
        report = checks.check_run(rotframes.simulate(name))
        assert report.ok, report.table()
