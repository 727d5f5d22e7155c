"""The checker in both directions: every correct log passes, every planted fault is caught
by the class that covers it, named with its quantity and time."""

from __future__ import annotations

import numpy as np
import pytest

import rotframes
from rotframes import Run
from rotframes.kinematics import FrameMotion, ParticleMotion, cross, forward, to_S
from rotframes.replay.checks import check_run
from rotframes.scenarios import all_scenarios
from rotframes.scenarios.base import get, resolve_params

ALL = [s.name for s in all_scenarios()]


def _rebuild(run, t=None, R=None, vectors=None, meta=None, **changes):
    vec = dict(run.vectors)
    vec.update(vectors or {})
    vec.update(changes)
    return Run(run.t if t is None else t, run.R if R is None else R, vec,
               run.meta if meta is None else meta, strict=False)


def _failed(rep):
    return {r.name: r for r in rep.results if r.status == "fail"}


def _classes(rep):
    return {r.cls for r in rep.results if r.status == "fail"}


# -- no false alarms ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_every_scenario_passes_at_its_default_sampling(name):
    rep = check_run(rotframes.simulate(name), name)
    assert rep.ok, rep.table()


@pytest.mark.parametrize("name", ALL)
@pytest.mark.parametrize("steps", [100, 20001])
def test_every_scenario_passes_coarse_and_fine(name, steps):
    """100 samples over the default duration (e.g. one turntable revolution for T0), and a
    fine grid where rounding, not truncation, dominates the finite differences."""
    sc = get(name)
    p = resolve_params(sc, {})
    t_end = sc.default_t_end(p)
    rep = check_run(rotframes.simulate(name, t_end=t_end, steps=steps), name)
    assert rep.ok, rep.table()


@pytest.mark.parametrize("name", ALL)
def test_every_scenario_passes_on_non_uniform_steps(name):
    sc = get(name)
    p = resolve_params(sc, {})
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    h = rng.uniform(0.3, 1.7, 600)
    t = np.r_[0.0, np.cumsum(h)]
    t *= sc.default_t_end(p) / t[-1]
    rep = check_run(sc.func(t, **p), name)
    assert rep.ok, rep.table()


def test_one_revolution_in_100_steps_with_euler_terms():
    run = rotframes.simulate("turntable-spiral", omega=1.0, omega_dot=0.3, Omega=10.0, V=0.0,
                             t_end=2 * np.pi, steps=100)
    rep = check_run(run)
    assert rep.ok, rep.table()


@pytest.mark.parametrize("faulty", [False, True])
def test_windows_give_the_same_verdict_as_one_pass(faulty):
    run = rotframes.simulate("flying-camera", steps=3001)
    if faulty:
        x = run["v_Sp"].copy()
        x[1234] *= 1 + 1e-8
        run = _rebuild(run, v_Sp=x)
    whole = check_run(run)
    parts = check_run(run, window=257)
    assert whole.ok is (not faulty) and parts.ok is (not faulty)
    for a, b in zip(whole.results, parts.results, strict=True):
        assert (a.name, a.status, a.samples, a.failures) == (b.name, b.status, b.samples,
                                                             b.failures)
        if a.status == "fail":
            assert a.t == b.t and a.worst == pytest.approx(b.worst, rel=1e-6)


# -- planted faults -----------------------------------------------------------------------
@pytest.fixture(scope="module", params=["turntable-spiral", "flying-camera",
                                        "turntable-flying-ant"])
def good(request):
    kw = {"omega_dot": 0.2} if request.param.startswith("turntable") else {}
    if request.param == "turntable-flying-ant":
        kw["b"] = 0.7
    return rotframes.simulate(request.param, steps=400, **kw)


def test_fixture_logs_pass(good):
    assert check_run(good).ok


def _must_fail(rep, cls, quantity=None):
    assert not rep.ok, "a planted fault passed"
    assert cls in _classes(rep), f"{cls} did not catch it: {sorted(_failed(rep))}"
    if quantity is not None:
        names = {r.quantity for r in rep.results if r.status == "fail"}
        assert quantity in names, names


def test_wrong_sign_of_coriolis(good):
    bad = good["a_SS"] - 4 * cross(good["omega"], good["vp_Sp"])
    _must_fail(check_run(_rebuild(good, a_SS=bad)), "identities", "a_SS")


def test_wrong_sign_of_centrifugal_in_a_prime_S(good):
    w, rp = good["omega"], good["rp"]
    bad = good["ap_SS"] - 2 * cross(w, cross(w, rp))
    _must_fail(check_run(_rebuild(good, ap_SS=bad)), "identities", "ap_SS")


@pytest.mark.parametrize("pair", [("vp_S", "v_Sp"), ("a_SSp", "a_SpS"), ("ap_SS", "a_SS"),
                                  ("b_S", "b_Sp")])
def test_swapped_pair(good, pair):
    x, y = pair
    bad = _rebuild(good, **{x: good[y], y: good[x]})
    if np.array_equal(good[x], good[y]):
        pytest.skip(f"{x} = {y} in {good.meta['scenario']}: swapping them changes nothing")
    _must_fail(check_run(bad), "identities")


@pytest.mark.parametrize("name", ["v_S", "ap_SpSp", "rp", "omega"])
def test_vector_in_the_wrong_basis(good, name):
    if np.allclose(good.in_Sp(name), good[name], rtol=0, atol=1e-15):
        pytest.skip(f"{name} has the same components in S and S' in "
                    f"{good.meta['scenario']} (ω along its fixed axis of rotation: R leaves it "
                    "unchanged): a wrong basis cannot show")
    bad = _rebuild(good, **{name: good.in_Sp(name)})
    rep = check_run(bad)
    assert not rep.ok


def test_transposed_rotation(good):
    bad = _rebuild(good, R=np.swapaxes(good.R, 1, 2))
    rep = check_run(bad)
    _must_fail(rep, "derivatives")
    assert "Ṙ Rᵀ = −[ω']× (ω from the attitude)" in _failed(rep)


def test_transposed_rotation_with_logged_S_prime_components(good):
    vec_Sp = {n: good.in_Sp(n) for n in good.names()}
    bad = Run(good.t, np.swapaxes(good.R, 1, 2), good.vectors, good.meta, vectors_Sp=vec_Sp,
              strict=False)
    _must_fail(check_run(bad), "bases")


def _with_Sp(run, **Sp):
    """``run`` carrying every vector's S' components, some of them replaced."""
    vec_Sp = {n: run.in_Sp(n) for n in run.names()}
    vec_Sp.update(Sp)
    return Run(run.t, run.R, run.vectors, run.meta, vectors_Sp=vec_Sp, strict=False)


BASES = "(X)' = R (X) for every vector in both bases"


def test_bases_names_the_vector_and_counts_the_samples(good):
    """Three samples of one vector's S' components in the wrong basis (Rᵀ x for R x)."""
    x = good.in_Sp("vp_S").copy()
    bad_i = [17, 230, 231]
    for i in bad_i:
        x[i] = good.R[i].T @ good["vp_S"][i]
    if np.allclose(x[bad_i], good.in_Sp("vp_S")[bad_i], rtol=0, atol=1e-12):
        pytest.skip("R is symmetric at these samples")
    rep = check_run(_with_Sp(good, vp_S=x))
    res = _failed(rep)[BASES]
    assert (res.quantity, res.failures) == ("vp_S", 3)
    assert res.t in good.t[bad_i]


def test_bases_of_a_zero_vector(good):
    """A vector zero in both bases passes (0/0); zero in S only fails, named."""
    zero = np.zeros_like(good["omega"])
    Sp = {n: good.in_Sp(n) for n in good.names()}
    Sp["F"] = zero
    ok = Run(good.t, good.R, {**good.vectors, "F": zero}, good.meta, vectors_Sp=Sp,
             strict=False)
    assert _failed(check_run(ok)).get(BASES) is None
    Sp["F"] = zero.copy()
    Sp["F"][5] = (0.0, 1e-100, 0.0)
    bad = Run(good.t, good.R, {**good.vectors, "F": zero}, good.meta, vectors_Sp=Sp,
              strict=False)
    res = _failed(check_run(bad))[BASES]
    assert (res.quantity, res.failures, res.t) == ("F", 1, good.t[5])


@pytest.mark.parametrize("factor", [1.01, 1 + 1e-9, -1.0])
def test_scaled_omega(good, factor):
    bad = _rebuild(good, omega=good["omega"] * factor)
    _must_fail(check_run(bad), "identities")


@pytest.mark.parametrize("name", ["v_S", "rp", "ap_SSp"])
def test_one_quantity_shifted_by_one_sample(good, name):
    shifted = np.r_[good[name][:1], good[name][:-1]]
    if np.abs(shifted - good[name]).max() <= 1e-12 * np.abs(good[name]).max():
        pytest.skip(f"{name} is constant in {good.meta['scenario']}: a shift by one "
                    "sample changes nothing")
    _must_fail(check_run(_rebuild(good, **{name: shifted})), "identities")


def test_time_stamps_shifted_for_part_of_the_log(good):
    """The samples are right, but half of the time stamps are late by 1/4 step."""
    t = good.t.copy()
    t[200:] += 0.25 * (t[1] - t[0])
    _must_fail(check_run(_rebuild(good, t=t)), "derivatives")


def test_time_axis_scaled(good):
    _must_fail(check_run(_rebuild(good, t=good.t * 1.001)), "derivatives")


@pytest.mark.parametrize("name", ["a_SS", "r", "vp_Sp", "b_SpS", "ap_SpS"])
def test_tiny_error_on_a_few_samples(good, name):
    x = good[name].copy()
    x[150:153] *= 1 + 1e-9
    x[150:153] += 1e-9 * max(np.abs(x).max(), 1.0)  # also where a component is zero
    rep = check_run(_rebuild(good, **{name: x}))
    assert not rep.ok
    worst = max((r for r in rep.results if r.status == "fail"), key=lambda r: r.ratio)
    assert good.t[150] <= worst.t <= good.t[152]


def test_tiny_rotation_error_on_a_few_samples_is_caught_by_orthonormality(good):
    R = good.R.copy()
    R[100, 0, 0] += 1e-12
    rep = check_run(_rebuild(good, R=R))
    assert "R orthonormal" in _failed(rep)
    assert _failed(rep)["R orthonormal"].t == good.t[100]


def test_nan_is_reported_with_quantity_and_time(good):
    x = good["ap_SSp"].copy()
    x[77, 1] = np.nan
    rep = check_run(_rebuild(good, ap_SSp=x))
    f = _failed(rep)["finite values"]
    assert f.quantity == "ap_SSp" and f.t == good.t[77]


def test_missing_quantity_fails_structure(good):
    vec = dict(good.vectors)
    del vec["a_SpS"]
    rep = check_run(Run(good.t, good.R, vec, good.meta, strict=False))
    assert "a_SpS" in _failed(rep)["required quantities"].detail


def test_false_special_case_claim(good):
    if good.meta["special_case"] == "SC1":
        pytest.skip(f"{good.meta['scenario']} is special case SC1: the claim planted as "
                    "false is true")
    bad = _rebuild(good, meta={**good.meta, "special_case": "SC1"})
    _must_fail(check_run(bad), "identities")


def _momenta(vec, m):
    """L = r × m v and L' = r' × m v' of the (consistently faulty) motion (1.9.3), (1.9.6)."""
    vec["L"] = m * np.cross(vec["r"], vec["v_S"])
    vec["Lp"] = m * np.cross(vec["rp"], vec["vp_Sp"])


@pytest.mark.parametrize("eps, steps", [(1e-2, 100), (1e-5, 4001)])
def test_consistent_log_with_a_wrong_natural_velocity(eps, steps):
    """Every identity holds (all derived from r', v', a' by the forward problem), but v' is
    not the derivative of r': only the independent derivative check can see it."""
    good = rotframes.simulate("flying-camera", steps=steps)
    frame = FrameMotion(good.R, good["omega"], good["omega_dot"], good["b"], good["b_S"],
                        good["b_SS"])
    vec = forward(frame, ParticleMotion(good["rp"], good["vp_Sp"] * (1 + eps),
                                        good["ap_SpSp"]))
    _momenta(vec, good.meta["mass"])
    rep = check_run(Run(good.t, good.R, vec, good.meta, strict=False))
    assert _classes(rep) == {"derivatives"}, rep.table()


def test_consistent_log_with_a_wrong_attitude_rate():
    """ω scaled consistently through the whole forward problem: only Ṙ Rᵀ = −[ω']× sees it."""
    good = rotframes.simulate("turntable-ant", steps=1001)
    w = good["omega"] * 1.001
    frame = FrameMotion(good.R, w, good["omega_dot"], good["b"], good["b_S"] + cross(
        w - good["omega"], good["b"]), good["b_SS"])
    vp = to_S(good.R, good.in_Sp("vp_Sp"))
    vec = forward(frame, ParticleMotion(good["rp"], vp, good["ap_SpSp"]))
    _momenta(vec, good.meta["mass"])
    rep = check_run(Run(good.t, good.R, vec, good.meta, strict=False))
    assert "derivatives" in _classes(rep)


def test_dynamics_catches_a_wrong_force():
    good = rotframes.simulate("turntable-projectiles", steps=200)
    assert check_run(good).ok
    F = good["F"].copy()
    F[50] += 1e-6
    rep = check_run(_rebuild(good, F=F))
    assert "F = m a (S inertial)" in _failed(rep)


def test_dynamics_catches_a_wrong_fictitious_force():
    good = rotframes.simulate("turntable-flying-ant", steps=200)
    rep = check_run(_rebuild(good, F_coriolis=-good["F_coriolis"]))
    assert _classes(rep) == {"dynamics"}






def test_a_conserved_quantity_the_log_cannot_show_fails_with_its_reason():
    run = rotframes.simulate("rigid-rotor", steps=300)
    meta = {**run.meta, "conserved": {**run.meta["conserved"], "bad": "delta + 1"}}
    rep = check_run(Run(run.t, run.R, run.vectors, meta, scalars=run.scalars))
    res = _failed(rep)["conserved bad = delta + 1"]
    assert "unknown name 'delta'" in res.line()
    assert set(_failed(rep)) == {"conserved bad = delta + 1"}  # the others still judged


@pytest.mark.parametrize("name, vector", [("turntable-spiral", "L"), ("turntable-spiral", "Lp"),
                                          ("rigid-body", "L"), ("heavy-top", "Lp")])
def test_angular_momentum_faults(name, vector):
    """(1.9.3), (1.9.6) and (I.2): L and L' are checked against r, v and I ω."""
    run = rotframes.simulate(name, steps=500)
    x = run[vector].copy()
    x[200:203] += 1e-9 * (np.abs(x).max() or 1.0)  # L' of a marker fixed in a body is 0
    bad = Run(run.t, run.R, {**run.vectors, vector: x}, run.meta, scalars=run.scalars,
              strict=False)
    _must_fail(check_run(bad), "identities", vector)


def test_rigid_angular_momentum_is_I_omega_in_the_principal_axes():
    """An independent L' = I'ω' per component: equal to the logged L in S' components."""
    run = rotframes.simulate("rigid-body", steps=200)
    I = np.array([run.meta["params"][k] for k in ("I1", "I2", "I3")])
    assert run.meta["inertia"] == list(I)
    np.testing.assert_allclose(run.in_Sp("L"), I * run.in_Sp("omega"), rtol=0, atol=1e-14)


# -- sampling too coarse to differentiate ---------------------------------------------------
@pytest.mark.parametrize("name", ALL)
def test_every_scenario_passes_sampled_far_too_coarsely(name):
    """30 samples over three default durations (ten a turntable revolution, with the
    particle's own motion aliased): the derivatives say "not judged", nothing fails."""
    sc = get(name)
    p = resolve_params(sc, {})
    rep = check_run(rotframes.simulate(name, t_end=3 * sc.default_t_end(p), steps=30), name)
    assert rep.ok, rep.table()


def test_too_coarse_is_reported_not_passed_silently():
    sc = get("turntable-spiral")
    run = rotframes.simulate("turntable-spiral", t_end=3 * sc.default_t_end(
        resolve_params(sc, {})), steps=30)
    res = {r.name: r for r in check_run(run).results}["d/dt_S r = v"]
    assert res.status == "skip" and "not judged" in res.detail


def test_fine_sampling_of_a_pendulum_released_from_rest():
    """10^5 steps: near the release v is tiny and rounded against the phase offset K of
    (C.4.26), which meta["time_origin"] declares."""
    run = rotframes.simulate("simple-pendulum", steps=100_000)
    assert run.meta["time_origin"] < 0
    assert check_run(run).ok


@pytest.mark.parametrize("size", [1e-2, 1.0])
def test_a_large_glitch_is_judged_not_taken_for_coarse_sampling(size):
    """A glitch of 1% or 100% of |r| on 3 samples of a fine log raises the truncation
    estimate there, but over too few samples to be taken for unresolved motion."""
    good = rotframes.simulate("turntable-spiral", steps=4001)
    r = good["r"].copy()
    r[2000:2003] *= 1 + size
    res = _failed(check_run(_rebuild(good, r=r)))
    assert "d/dt_S r = v" in res and "(6.1) r = r' + b" in res


def test_a_time_shift_on_a_few_samples_is_caught():
    """Every vector of 5 samples evaluated half a step late: consistent with every identity,
    only the derivatives can see it, and the gate must not hide it."""
    sc = get("flying-camera")
    p = resolve_params(sc, {})
    t = np.linspace(0.0, sc.default_t_end(p), 4001)
    shifted = t.copy()
    shifted[2000:2005] += 0.5 * (t[1] - t[0])
    good, late = sc.func(t, **p), sc.func(shifted, **p)
    vec = {n: np.where((np.arange(t.size) >= 2000)[:, None] & (np.arange(t.size) < 2005)[:, None],
                       late[n], good[n]) for n in good.names()}
    R = np.where(((np.arange(t.size) >= 2000) & (np.arange(t.size) < 2005))[:, None, None],
                 late.R, good.R)
    rep = check_run(Run(t, R, vec, good.meta, strict=False))
    assert _classes(rep) == {"derivatives"}, rep.table()
