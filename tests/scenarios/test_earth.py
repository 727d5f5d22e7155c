"""E1 earth-surface against (8.5.6-9), an independent inertial integration, and the
consistency helpers the pendulum and satellite tests share (finite differences of the logged
S and S' component histories, the force balance (8.1.8), the declared conserved quantities).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotframes.scenarios import get, simulate
from rotframes.schemas.catalogue import CATALOGUE, QUANTITIES

MY_SCENARIOS = ("earth-surface", "tethered-pair", "simple-pendulum", "spherical-pendulum",
                "foucault", "dumbbell-cog", "dumbbell-satellite")


# ------------------------------------------------------------------ common helpers
def derivative_errors(run, fd) -> dict[str, float]:
    """Relative error of d/dt(logged components) against the logged derivative, per pair.

    S components of X against S components of ∂S X, S' components (R X) against S'
    components of ∂S' X, for every catalogue pair (X, d_S / d_Sp) logged; plus
    Ṙ Rᵀ = −[ω']× (docs/physics.md).  The scale is the size of the derivative, floored by the
    rounding bound of the difference quotient itself (identically-zero derivatives).
    """
    t = run.t
    h = t[1] - t[0]
    kind_max: dict[str, float] = {}
    for name in run.names():
        kind = CATALOGUE[name].kind
        kind_max[kind] = max(kind_max.get(kind, 0.0), float(np.abs(run[name]).max()))

    def rel(err, logged, hist, floor=0.0):
        # the FD's own rounding, eps·Σ|w|·max|X|/h (Σ|w| < 3 for fd8), is forgiven; a
        # derivative that cancels to ~0 is held to 1e-4 of the largest of its kind
        rb = 64 * 2.2e-16 * 3 * np.abs(hist).max() / h
        return float(max(err - rb, 0.0) / max(np.abs(logged).max(), rb, floor, 1e-300))

    out = {}
    for q in QUANTITIES:
        if q.name not in run:
            continue
        for dname, frame in ((q.d_S, "S"), (q.d_Sp, "Sp")):
            if dname is None or dname not in run:
                continue
            hist = run[q.name] if frame == "S" else run.in_Sp(q.name)
            logged = run[dname] if frame == "S" else run.in_Sp(dname)
            core, d = fd(t, hist)
            out[f"d{frame} {q.name} = {dname}"] = rel(
                np.abs(d - logged[core]).max(), logged, hist,
                1e-4 * kind_max[CATALOGUE[dname].kind])
    core, Rd = fd(t, run.R)
    W = np.einsum("nij,nkj->nik", Rd, run.R[core])  # Ṙ Rᵀ = −[ω']×
    w_Sp = run.in_Sp("omega")[core]
    w_fd = -0.5 * np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0],
                            W[:, 1, 0] - W[:, 0, 1]], axis=1)
    out["R"] = rel(np.abs(w_fd - w_Sp).max(), w_Sp, np.ones(1))
    return out


def dynamics_errors(run) -> dict[str, float]:
    """m a = F and m a' = F + ΣF_fict (8.1.8), and each fictitious force by hand."""
    m = run.meta["mass"]
    F, a, ap = run["F"], run["a_SS"], run["ap_SpSp"]
    w, wd, rp, vp, bss = (run[k] for k in ("omega", "omega_dot", "rp", "vp_Sp", "b_SS"))
    scale = max(np.abs(F).max(), m * np.abs(a).max(), m * np.abs(bss).max(), 1e-300)
    fict = run["F_frame"] + run["F_centrifugal"] + run["F_coriolis"] + run["F_euler"]
    by_hand = {"F_frame": -m * bss, "F_centrifugal": -m * np.cross(w, np.cross(w, rp)),
               "F_coriolis": -2 * m * np.cross(w, vp), "F_euler": -m * np.cross(wd, rp)}
    out = {"F = m a": np.abs(F - m * a).max() / scale,
           "m a' = F + fict": np.abs(m * ap - F - fict).max() / scale}
    for k, v in by_hand.items():
        out[k] = np.abs(run[k] - v).max() / scale
    return {k: float(v) for k, v in out.items()}


def eval_expr(run, expr: str) -> np.ndarray:
    """Evaluate a meta["conserved"] expression (trusted, test-only): vectors component-first
    (3, N) so that ``x[i]`` and ``R[i, j]`` index components, as the language specifies."""
    names = {"dot": lambda a, b: (a * b).sum(axis=0), "norm": lambda a: np.sqrt((a * a).sum(0)),
             "cross": lambda a, b: np.cross(a, b, axis=0), "sqrt": np.sqrt, "sin": np.sin,
             "cos": np.cos, "tan": np.tan, "arcsin": np.arcsin, "arccos": np.arccos,
             "arctan2": np.arctan2, "abs": np.abs, "pi": math.pi, "m": run.meta["mass"],
             "R": np.moveaxis(run.R, 0, -1)}
    for k, v in run.meta["params"].items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            names[k] = float(v)
    names.update(run.scalars)
    for n in run.names():
        names[n] = run[n].T
        names["Sp_" + n] = run.in_Sp(n).T
    return np.broadcast_to(eval(expr, {"__builtins__": {}}, names), run.t.shape)  # noqa: S307


def assert_consistent(run, fd, *, deriv_tol: float = 1e-8, dyn_tol: float = 1e-12) -> None:
    """The four velocities and eight accelerations against finite differences; forces."""
    errs = derivative_errors(run, fd)
    assert len(errs) >= 20
    bad = {k: v for k, v in errs.items() if not v < deriv_tol}
    assert not bad, bad
    if "F" in run:
        dyn = dynamics_errors(run)
        bad = {k: v for k, v in dyn.items() if not v < dyn_tol}
        assert not bad, bad


def assert_conserved(run, by_hand: dict[str, np.ndarray], rtol: float) -> None:
    """Declared conserved quantities: the expression equals the hand-written numpy and is
    constant to ``rtol`` relative to the hand-given scale: ``{name: (value, scale[, rtol])}``."""
    declared = run.meta["conserved"]
    assert set(declared) == set(by_hand), (declared, list(by_hand))
    for name, spec in by_hand.items():
        value, scale = spec[0], spec[1]
        tol = spec[2] if len(spec) > 2 else rtol
        got = eval_expr(run, declared[name])
        np.testing.assert_allclose(got, value, rtol=1e-12, atol=1e-12 * scale, err_msg=name)
        drift = np.abs(value - value[0]).max()
        assert drift <= tol * scale, (name, drift, scale)


# ------------------------------------------------------------------ registry
@pytest.mark.parametrize("name", MY_SCENARIOS)
def test_registry_entry_is_documented(name):
    sc = get(name)
    assert sc.section and sc.summary and ":" in sc.section
    for p in sc.params:
        assert p.doc, p.name
        if p.kind in ("float", "int"):
            assert p.unit, p.name
    run = simulate(name)  # defaults give a valid run with the metadata the checker reads
    meta = run.meta
    assert meta["inertial"] is True and meta["special_case"] in ("SC1", "SC1+SC2")
    assert meta["conserved"] and all(isinstance(v, str) for v in meta["conserved"].values())
    assert run.n >= 500


# ------------------------------------------------------------------ E1 (a): at rest
@pytest.mark.parametrize("lat", [0.0, 30.0, 45.0, 60.0, -40.0])
def test_rest_effective_gravity(lat, fd):
    """g − g0 = ω²R_E cosα ρ̂ ≈ 0.0337 cosα m/s² (8.5.8-9), from the logged a = ω×(ω×b)."""
    run = simulate("earth-surface", mode="rest", latitude_deg=lat, steps=201)
    ca = math.cos(math.radians(lat))
    a = run["a_SS"]
    ratio = np.linalg.norm(a, axis=1) / ca
    assert np.all(np.round(ratio, 4) == 0.0337)  # the document's 337e-4, 3 digits
    assert np.abs(ratio - 0.0337).max() < 4e-5
    # a points at the axis, perpendicular to e3 (ρ̂ direction)
    assert np.abs(a[:, 2]).max() < 1e-18
    # |v| = ω R_E cosα ≈ 463 cosα m/s
    assert np.abs(np.linalg.norm(run["v_S"], axis=1) - 463.1 * ca).max() < 0.1
    # plumb line tilt ≈ (ω²R_E/g0) sinα cosα (≈ 0.10° at 45°)
    tilt = run.scalars["plumb_tilt"]
    assert abs(np.degrees(tilt[0]) - np.degrees(0.0337 / 9.8 * abs(math.sin(math.radians(lat)))
                                                 * ca)) < 2e-4
    assert_consistent(run, fd)
    r = run["r"]
    assert_conserved(run, {
        "radius": (np.linalg.norm(r, axis=1), 6.37e6),
        "speed": (np.linalg.norm(run["v_S"], axis=1), 463.0),
        "L_z": (np.cross(r, run["v_S"])[:, 2], 6.37e6 * 463.0),
        "height": (run.in_Sp("rp")[:, 2], 1.0),
    }, 1e-13)


def test_rest_plumb_tilt_45():
    run = simulate("earth-surface", mode="rest", latitude_deg=45.0, steps=11)
    assert abs(np.degrees(run.scalars["plumb_tilt"][0]) - 0.0985) < 0.0015  # "≈ 0.10°"


# ------------------------------------------------------------------ E1 (b): dropped
def test_drop_eastward_deflection(fd):
    """h = 100 m at 45°: ≈ (1/3) ω g t³ cosα = 1.55 cm (docs/scenarios.md E1)."""
    run = simulate("earth-surface", mode="drop", h=100.0, latitude_deg=45.0, steps=1001)
    t_fall = math.sqrt(2 * 100.0 / 9.8)
    assert run.t[-1] == pytest.approx(t_fall, rel=1e-12)
    rp = run.in_Sp("rp")
    east, height = rp[-1, 0], rp[-1, 2]
    assert abs(height) < 1e-4  # hits the ground at t = √(2h/g)
    assert round(east * 100, 2) == 1.55
    assert east == pytest.approx(7.27e-5 * 9.8 * t_fall ** 3 * math.cos(math.pi / 4) / 3,
                                 rel=1e-3)
    assert abs(rp[-1, 1]) < 1e-5  # north deflection only at second order in ω (~ω²t²h)
    assert_consistent(run, fd)
    vp = run["vp_Sp"]
    assert_conserved(run, {"jacobi": (0.5 * np.einsum("ni,ni->n", vp, vp)
                                      + 9.8 * rp[:, 2], 980.0)}, 1e-12)


def test_drop_central_matches_inertial_integration(fd):
    """g_model=central: integrate r̈ = −GM r/|r|³ in S here and compare r − b with r'."""
    R_E, g, lat, h = 6.37e6, 9.8, math.radians(30.0), 200.0
    run = simulate("earth-surface", mode="drop", g_model="central", h=h, latitude_deg=30.0,
                   lambda0=0.4, steps=801)
    GM = g * R_E ** 2
    w = np.array([0.0, 0.0, 7.27e-5])
    up0 = np.array([math.cos(lat) * math.cos(0.4), math.cos(lat) * math.sin(0.4), math.sin(lat)])
    r0 = (R_E + h) * up0
    v0 = np.cross(w, r0)

    def f(_t, y):
        r = y[:3]
        return np.concatenate([y[3:], -GM * r / np.linalg.norm(r) ** 3])

    sol = solve_ivp(f, (0, run.t[-1]), np.concatenate([r0, v0]), method="LSODA", rtol=1e-13,
                    atol=1e-9, t_eval=run.t)
    rp_ref = sol.y[:3].T - run["b"]
    assert np.abs(rp_ref - run["rp"]).max() < 2e-6
    assert np.abs(sol.y[3:].T - run["v_S"]).max() < 2e-8
    assert_consistent(run, fd)
    r, v, vp = run["r"], run["v_S"], run["vp_Sp"]
    L = np.cross(r, v)
    wr = np.cross(w, r)
    jac = (0.5 * np.einsum("ni,ni->n", vp, vp) - GM / np.linalg.norm(r, axis=1)
           - 0.5 * np.einsum("ni,ni->n", wr, wr))
    assert_conserved(run, {"jacobi": (jac, GM / R_E), "L_x": (L[:, 0], R_E * 463),
                           "L_y": (L[:, 1], R_E * 463), "L_z": (L[:, 2], R_E * 463)}, 1e-13)
    # the east deflection is the uniform model's to first order
    assert run.in_Sp("rp")[-1, 0] == pytest.approx(
        7.27e-5 * g * run.t[-1] ** 3 * math.cos(lat) / 3, rel=5e-3)


def test_drop_force_model_meta():
    uni = simulate("earth-surface", steps=101).meta
    cen = simulate("earth-surface", g_model="central", steps=101).meta
    assert uni["force_physical"] is False and "8.5.7" in uni["force_model"]
    assert cen["force_physical"] is True
    assert uni["integration"]["method"] == "DOP853" and uni["integration"]["rtol"] <= 1e-12


# ------------------------------------------------------------------ the checker
@pytest.mark.parametrize("name", MY_SCENARIOS)
def test_default_run_passes_the_checker(name):
    """Each scenario's default run passes every check of rotframes.replay.checks."""
    checks = pytest.importorskip("rotframes.replay.checks")
    check = getattr(checks, "check", None) or checks.check_run
    report = check(simulate(name))
    assert report.ok, "\n".join(c.line() for c in report.failed)


def test_runaway_integration_is_abandoned_with_one_line() -> None:
    """Regression: a right-hand side that forces tiny steps must not run for hours."""
    from rotframes.errors import ScenarioError
    from rotframes.scenarios.ode import dop853

    def wild(t: float, y: np.ndarray) -> np.ndarray:  # y' = 1e6 cos(1e6 t): 10^6 rad/s
        return np.array([1e6 * np.cos(1e6 * t)])

    with pytest.raises(ScenarioError, match=r"abandoned after 5,000 evaluations"):
        dop853(wild, np.zeros(1), (0.0, 10.0), rtol=1e-12, atol=1e-12, max_nfev=5000)
    sol = dop853(lambda t, y: -y, np.ones(1), (0.0, 1.0), rtol=1e-12, atol=1e-14)
    assert abs(sol.sol(1.0)[0] - np.exp(-1.0)) < 1e-11
