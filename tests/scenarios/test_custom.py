"""custom, flying-camera and euler-angles against sympy.physics.vector; bad custom input.

The independent side: S and S' as ``ReferenceFrame``s, S' oriented by a Body 'ZXZ'
rotation through (φ, θ, ψ) (App. H), the boom b and the particle as vectors, and every
catalogue quantity as ``.dt(frame)`` derivatives (1.8.4-6).  The symbolic model is built
once with the angles, b and the particle components as undetermined functions of t; each
case substitutes their values and exact derivatives at a few sample times.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy
from sympy.physics.vector import ReferenceFrame, dynamicsymbols

import rotframes
from rotframes.errors import ParameterError

H1_EULER = ("0.3 + 0.7*t + 0.2*t**2", "0.5 + 0.3*sin(2*t)", "-0.4*t + 0.1*t**3")
H1_MARKER = ("2 - t", "sin(t)", "cos(2*t)/3")
G0_BOOM = ("1 + cos(t)", "sin(3*t)/2", "t**2/5")
TIMES = (0.0, 0.7, 1.9, 3.0)
NAMES = ("omega", "omega_dot", "b", "b_S", "b_Sp", "b_SS", "b_SSp", "b_SpS", "b_SpSp", "r",
         "rp", "v_S", "v_Sp", "vp_S", "vp_Sp", "a_SS", "a_SSp", "a_SpS", "a_SpSp", "ap_SS",
         "ap_SSp", "ap_SpS", "ap_SpSp")


@functools.lru_cache(maxsize=2)
def _model(problem: str) -> tuple[list, dict]:
    """Every catalogue vector (S components) in terms of q(t), b(t), x(t) and derivatives."""
    t = dynamicsymbols._t
    q, bb, x = dynamicsymbols("q1:4"), dynamicsymbols("b1:4"), dynamicsymbols("x1:4")
    S, Sp = ReferenceFrame("S"), ReferenceFrame("Sp")
    Sp.orient_body_fixed(S, tuple(q), "ZXZ")
    frames = {"S": S, "Sp": Sp}
    b = bb[0] * S.x + bb[1] * S.y + bb[2] * S.z
    if problem == "forward":
        rp = x[0] * Sp.x + x[1] * Sp.y + x[2] * Sp.z
        r = b + rp
    else:
        r = x[0] * S.x + x[1] * S.y + x[2] * S.z
        rp = r - b
    w = Sp.ang_vel_in(S)
    vec = {"omega": w, "omega_dot": w.dt(S), "b": b, "r": r, "rp": rp}
    for base, v in (("v", r), ("vp", rp)):
        for f in frames:
            vec[f"{base}_{f}"] = v.dt(frames[f])
    for base, v in (("a", r), ("ap", rp), ("b", b)):
        for inner in frames:
            d1 = v.dt(frames[inner])
            if base == "b":
                vec[f"b_{inner}"] = d1
            for outer in frames:
                vec[f"{base}_{outer}{inner}"] = d1.dt(frames[outer])
    syms = []
    for f in (*q, *bb, *x):
        syms += [f, f.diff(t), f.diff(t, 2)]
    out = {k: v.to_matrix(S) for k, v in vec.items()}
    out["R"] = Sp.dcm(S)  # R_ij = e'_i · e_j (1.1.2)
    return syms, out


def reference(problem: str, euler, b, x, times=TIMES) -> dict[str, np.ndarray]:
    """Catalogue vectors and R at ``times`` from sympy.physics.vector."""
    syms, model = _model(problem)
    tt = sympy.Symbol("t")
    exprs = [sympy.sympify(e, locals={"t": tt}) for e in (*euler, *b, *x)]
    res: dict[str, list] = {k: [] for k in model}
    for time in times:
        vals = []
        for e in exprs:
            vals += [sympy.Float(e.subs(tt, time), 30), sympy.Float(e.diff(tt).subs(tt, time), 30),
                     sympy.Float(e.diff(tt, 2).subs(tt, time), 30)]
        sub = dict(zip(syms, vals, strict=True))
        for k, M in model.items():
            shape = (3, 3) if k == "R" else (3,)
            res[k].append(np.array(M.xreplace(sub).evalf(20), dtype=float).reshape(shape))
    return {k: np.array(v) for k, v in res.items()}


def _compare(run, ref, times=TIMES, atol=1e-12):
    idx = [run.index_at(x) for x in times]
    np.testing.assert_allclose(run.t[idx], times, atol=1e-15)
    np.testing.assert_allclose(run.R[idx], ref["R"], rtol=0, atol=atol, err_msg="R")
    assert set(NAMES) <= set(run.names())
    for name in NAMES:
        scale = max(1.0, float(np.abs(ref[name]).max()))
        np.testing.assert_allclose(run[name][idx], ref[name], rtol=0, atol=atol * scale,
                                   err_msg=name)


def test_flying_camera_matches_physics_vector():
    """G0: every frame term non-zero; all 4 velocities, 8 accelerations, 7 b derivatives."""
    run = rotframes.simulate("flying-camera", steps=301)
    ref = reference("forward", H1_EULER, G0_BOOM, H1_MARKER)
    assert np.abs(ref["b_Sp"]).max() > 0.1 and np.abs(ref["b_SpSp"]).max() > 0.1
    _compare(run, ref)
    assert run.meta["special_case"] == "SC2"


def test_euler_angles_matches_physics_vector():
    """H1: b = 0, the moving marker r' = (2 − t, sin t, cos(2t)/3)."""
    run = rotframes.simulate("euler-angles", steps=301)
    _compare(run, reference("forward", H1_EULER, ("0", "0", "0"), H1_MARKER))
    assert run.meta["special_case"] == "SC1+SC2"


def test_custom_forward_matches_physics_vector():
    """The docs/scenarios.md example (forward problem, r' given in S')."""
    euler, b, rp = ("0.3*t", "0.7", "sin(t)"), ("1", "0", "0.2*t**2"), ("1 - 0.1*t", "0", "0")
    run = rotframes.simulate("custom", euler=euler, b=b, rp=rp, mass=2.0, t_end=3.0,
                             steps=301)
    assert run.meta["mass"] == 2.0 and run.meta["problem"] == "forward"
    _compare(run, reference("forward", euler, b, rp))
    # L = r × m v (1.9.3) with the mass given
    np.testing.assert_allclose(run["L"], 2.0 * np.cross(run["r"], run["v_S"]), atol=1e-12)


def test_custom_inverse_matches_physics_vector():
    """The inverse problem (13.3.2a,b,d): r given in S, as comma-separated strings."""
    run = rotframes.simulate("custom", euler="0.2*t**2, 0.4 + 0.1*t, -t",
                             b="cos(t), sin(t), 0.5", r="(1 + t, exp(-t), atan2(t, 2))",
                             steps=301)
    assert run.meta["problem"] == "inverse"
    ref = reference("inverse", ("0.2*t**2", "0.4 + 0.1*t", "-t"), ("cos(t)", "sin(t)", "0.5"),
                    ("1 + t", "exp(-t)", "atan2(t, 2)"))
    _compare(run, ref)


def test_custom_default_is_the_design_example_and_file_input(tmp_path):
    """No input: the docs/scenarios.md example; a TOML file gives the same run (mass from
    the file)."""
    default = rotframes.simulate("custom")
    assert default.meta["params"]["euler"] == ["0.3*t", "0.7", "sin(t)"]
    path = tmp_path / "motion.toml"
    path.write_text('euler = ["0.3*t", "0.7", "sin(t)"]\nb = "1, 0, 0.2*t**2"\n'
                    'rp = ["1 - 0.1*t", 0, 0]\nmass = 2.5\n')
    run = rotframes.simulate("custom", file=str(path))
    assert run.meta["mass"] == 2.5
    np.testing.assert_array_equal(run["a_SS"], default["a_SS"])
    np.testing.assert_array_equal(run.R, default.R)


def test_custom_constants_broadcast_and_caret_power():
    run = rotframes.simulate("custom", euler="0, 0, 0", b="0, 0, 0", rp="t^2, 1, pi",
                             steps=11)
    np.testing.assert_allclose(run["rp"][:, 0], run.t**2, rtol=1e-15)
    np.testing.assert_allclose(run["ap_SpSp"][:, 0], 2.0, rtol=1e-15)
    assert np.all(run["rp"][:, 2] == np.pi) and run.meta["special_case"] == "SC1+SC2"


BAD = [
    ({"rp": "1, 0, 2*(t +"}, "rp[2]", "syntax"),
    ({"rp": "1, 0, t +* 2"}, "rp[2]", "syntax"),
    ({"rp": "1, 0, x"}, "rp[2]", "unknown symbol 'x'"),
    ({"rp": "1, 0, log(t - 1)"}, "rp[2]", "non-finite"),
    ({"rp": "1/(t - 1.5), 0, 0"}, "rp[0]", "non-finite"),
    ({"rp": "1, 0, 0", "r": "1, 0, 0"}, "rp and r", "both"),
    ({"euler": "t, 0, 0"}, "rp", "required"),
    ({"rp": "1, 0"}, "rp", "3 components"),
    ({"b": ("1", "2", "3", "4"), "rp": "0, 0, 0"}, "b", "3 components"),
    ({"euler": "t, 0, __import__('os')", "rp": "0,0,0"}, "euler[2]", "not allowed"),
    ({"rp": "t.real, 0, 0"}, "rp[0]", "not allowed"),
    ({"rp": "(lambda: 1)(), 0, 0"}, "rp[0]", "not allowed"),
    ({"rp": "9**9**9**9, 0, 0"}, "rp[0]", "exponent larger than 1024"),
    # the limits every evaluator shares (rotframes.exprlimits): exact powers, depth, literals
    ({"rp": "9**9**7, 0, 0"}, "rp[0]", "exponent larger than 1024"),
    ({"rp": "(t + 1)**(2**11), 0, 0"}, "rp[0]", "exponent larger than 1024"),
    ({"rp": "-" * 990 + "t, 0, 0"}, "rp[0]", "nested more than 40 deep"),
    ({"rp": "sin(" * 150 + "t" + ")" * 150 + ", 0, 0"}, "rp[0]", "nested more than 40 deep"),
    ({"rp": "9" * 400 + ", 0, 0"}, "rp[0]", "not finite"),
    ({"rp": "t" + "+t" * 1500 + ", 0, 0"}, "rp[0]", "more than 2000"),
    ({"rp": "sqrt(t - 2), 0, 0"}, "rp[0]", "non-finite"),
    ({"r": "abs(t), 0, 0"}, "r[0]", "not allowed"),
    ({"rp": "'a', 0, 0"}, "rp[0]", "not a number"),
    ({"rp": ", 0, 0"}, "rp[0]", "empty"),
]


@pytest.mark.parametrize("params, names, words", BAD, ids=[b[2] + ":" + b[1] for b in BAD])
def test_custom_bad_input_names_the_parameter(params, names, words):
    with pytest.raises(ParameterError) as exc:
        rotframes.simulate("custom", steps=21, **params)
    msg = str(exc.value)
    assert f"parameter {names}" in msg or f"parameters {names}" in msg, msg
    assert words in msg, msg


def test_custom_bad_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('euler = ["t", "0", "0"]\nrp = ["1", "0", "0"]\nomega = 3\n')
    with pytest.raises(ParameterError, match="unknown keys.*omega"):
        rotframes.simulate("custom", file=str(bad))
    with pytest.raises(ParameterError, match="parameter file"):
        rotframes.simulate("custom", file=str(tmp_path / "missing.toml"))
    with pytest.raises(ParameterError, match="one place"):
        rotframes.simulate("custom", file=str(bad), rp="1, 0, 0")
