"""Every identity of docs/physics.md on every scenario, and the logged derivatives against finite
differences of the logged component histories (independent of every formula)."""

from __future__ import annotations

import numpy as np
import pytest

import rotframes
from rotframes.scenarios import all_scenarios
from rotframes.schemas import CATALOGUE

NAMES = [s.name for s in all_scenarios()]


def X(a, b):
    return np.cross(a, b)


def _identities(run):
    """(name, terms summing to zero) for every relation of docs/physics.md, written out by hand."""
    g = run.__getitem__
    w, wd = g("omega"), g("omega_dot")
    r, rp, b = g("r"), g("rp"), g("b")
    v, vSp, vpS, vp = g("v_S"), g("v_Sp"), g("vp_S"), g("vp_Sp")
    a, aSSp, aSpS, aSp = g("a_SS"), g("a_SSp"), g("a_SpS"), g("a_SpSp")
    apS, apSSp, apSpS, ap = g("ap_SS"), g("ap_SSp"), g("ap_SpS"), g("ap_SpSp")
    bS, bSp, bSS, bSSp, bSpS, bSpSp = (g(n) for n in ("b_S", "b_Sp", "b_SS", "b_SSp",
                                                       "b_SpS", "b_SpSp"))
    return [
        ("r = r' + b", [r, -rp, -b]),
        ("G rule r", [v, -vSp, -X(w, r)]),
        ("G rule r'", [vpS, -vp, -X(w, rp)]),
        ("G rule b", [bS, -bSp, -X(w, b)]),
        ("G rule v", [a, -aSpS, -X(w, v)]),
        ("G rule v_S'", [aSSp, -aSp, -X(w, vSp)]),
        ("G rule v'_S", [apS, -apSpS, -X(w, vpS)]),
        ("G rule v'", [apSSp, -ap, -X(w, vp)]),
        ("G rule b_S", [bSS, -bSpS, -X(w, bS)]),
        ("G rule b_S'", [bSSp, -bSpSp, -X(w, bSp)]),
        ("v = v'_S + ḃ_S", [v, -vpS, -bS]),
        ("v_S' = v' + ḃ_S'", [vSp, -vp, -bSp]),
        ("a = a'_S + b̈_S", [a, -apS, -bSS]),
        ("a_S' = a' + b̈_S'", [aSp, -ap, -bSpSp]),
        ("a_SS' = a'_SS' + b̈_SS'", [aSSp, -apSSp, -bSSp]),
        ("a_S'S = a'_S'S + b̈_S'S", [aSpS, -apSpS, -bSpS]),
        ("commutator r", [aSpS, -aSSp, -X(wd, r)]),
        ("commutator r'", [apSpS, -apSSp, -X(wd, rp)]),
        ("(6.9) v", [v, -vp, -X(w, r), -bSp]),
        ("(7.4)", [apS, -ap, -X(wd, rp), -2 * X(w, vp), -X(w, X(w, rp))]),
        ("(7.6a)", [a, -ap, -X(wd, rp), -2 * X(w, vp), -X(w, X(w, rp)), -bSS]),
        ("(7.6b)", [a, -ap, -X(wd, r), -2 * X(w, vp), -X(w, X(w, r)), -2 * X(w, bSp),
                    -bSpSp]),
        ("(7.7)", [aSp, -ap, -bSpSp]),
        ("(7.2)", [apSpS, -ap, -X(wd, rp), -X(w, vp)]),
        ("(7.12)", [bSS, -bSpSp, -X(wd, b), -2 * X(w, bSp), -X(w, X(w, b))]),
    ]


@pytest.fixture(scope="module", params=NAMES)
def default_run(request):
    return rotframes.simulate(request.param)


def test_every_identity_to_float64_rounding(default_run):
    run = default_run
    for name, terms in _identities(run):
        scale = max(max(np.abs(term).max() for term in terms), 1e-300)
        err = np.abs(sum(terms)).max()
        assert err <= 1e-12 * scale, f"{run.meta['scenario']}: {name}: {err:.3g} vs {scale:.3g}"


def test_bases_and_rotation(default_run):
    run = default_run
    R = run.R
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", R, R), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-12)
    assert np.all(np.linalg.det(R) > 0)
    for name in run.names():
        np.testing.assert_array_equal(run.in_Sp(name), np.einsum("nij,nj->ni", R, run[name]))


def test_special_case_claims(default_run):
    run = default_run
    sc = run.meta["special_case"] or ""
    if "SC1" in sc:
        scale = max(np.abs(run["b_S"]).max(), np.abs(run["b_SS"]).max(), 1e-300)
        assert np.abs(run["b_Sp"]).max() <= 1e-12 * max(scale, 1.0)
        assert np.abs(run["b_SpSp"]).max() <= 1e-12 * max(scale, 1.0)


@pytest.mark.parametrize("name", NAMES)
def test_derivatives_against_finite_differences(name, fd):
    """d/dt of the S (S') components of X equals the S (S') components of ∂S X (∂S' X);
    Ṙ Rᵀ = −[ω']×; dω/dt = ω̇.  8th-order central differences on a fine grid."""
    sc = rotframes.scenarios.get(name)
    t_end = min(sc.default_t_end(dict((p.name, p.default) for p in sc.params)), 20.0)
    run = rotframes.simulate(name, t_end=t_end, steps=4001)
    t = run.t
    for q in CATALOGUE.values():
        if q.name not in run:
            continue
        for frame, target in (("S", q.d_S), ("Sp", q.d_Sp)):
            if target is None or target not in run:
                continue
            hist = run[q.name] if frame == "S" else run.in_Sp(q.name)
            want = run[target] if frame == "S" else run.in_Sp(target)
            inner, got = fd(t, hist)
            scale = max(np.abs(want).max(), np.abs(hist).max() / t_end, 1e-12)
            err = np.abs(got - want[inner]).max()
            assert err <= 1e-7 * scale, f"{name}: d/dt_{frame} {q.name} vs {target}: {err:.3g}"
    inner, Rdot = fd(t, run.R)
    W = -np.einsum("nij,nkj->nik", Rdot, run.R[inner])
    w_Sp = run.in_Sp("omega")[inner]
    np.testing.assert_allclose(W[:, 2, 1], w_Sp[:, 0], atol=1e-7 * max(1, np.abs(w_Sp).max()))
    np.testing.assert_allclose(W[:, 0, 2], w_Sp[:, 1], atol=1e-7 * max(1, np.abs(w_Sp).max()))
    np.testing.assert_allclose(W[:, 1, 0], w_Sp[:, 2], atol=1e-7 * max(1, np.abs(w_Sp).max()))
