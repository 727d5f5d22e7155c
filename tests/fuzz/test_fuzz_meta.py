"""Hostile metadata and conserved-quantity expressions in a Run handed to ``check``: the
report says what is wrong (a failed or skipped line), or one RotframesError is raised;
never a traceback, a hang or a runaway allocation."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rotframes
from rotframes.run import Run

from .sandbox import sandboxed

BASE = rotframes.simulate("turntable-spiral", steps=101)


def _with_meta(**changes: object) -> Run:
    meta = {**BASE.meta, **changes}
    return Run(BASE.t, BASE.R, dict(BASE.vectors), meta)


def _report_lines(run: Run) -> list[tuple[str, str, str]]:
    rep = rotframes.check(run, jobs=1)
    return [(r.name, r.status, str(getattr(r, "detail", ""))) for r in rep.results]


HOSTILE_META = {
    "mass": ["heavy", [1, 2], {"kg": 1}, -1.0, 0.0, 1e308, True, None],
    "inertial": ["yes", 3, [True]],
    "special_case": [5, ["a"], {"x": 1}, "no such case"],
    "integration": ["dop853", 5, {"rtol": "tight"}, {"rtol": -1}, {"rtol": 1e300}, [1]],
    "time_origin": ["now", [0], {"t": 0}, 1e308],
    "conserved": ["energy", 5, ["0.5*m"], {"e": 5}, {"e": ["x"]}, {"": "1"}],
    "params": [5, "x", [1, 2], {"Omega": "fast"}],
    "angular_momentum": [5, "spin", ["I omega"]],
    "inertia": ["big", [1, 2], [1, "a", 3], {"x": 1}, [1e308, 1e308, 1e308]],
}


@pytest.mark.parametrize("key,value", [(k, v) for k, vs in HOSTILE_META.items() for v in vs],
                         ids=lambda x: repr(x)[:24])
def test_hostile_metadata_values(key, value) -> None:
    extra = {"angular_momentum": "I omega"} if key == "inertia" else {}
    out = sandboxed(lambda: _report_lines(_with_meta(**{key: value}, **extra)), timeout=60)
    assert out.kind in ("value", "error"), f"meta {key}={value!r}: {out.value} {out.detail}"
    if out.kind == "error":
        assert "\n" not in out.value


HOSTILE_EXPRESSIONS = [
    "m*dot(v_S, v_S)**1e300", "1/(m-m)", "sqrt(-m)", "arcsin(2*m+5)", "r", "R",
    "v_S[5]", "R[0]", "dot(r)", "cross(r, r, r)", "nosuch(r)", "r.x", "m if m else 1",
    "lambda: 1", "__import__('os')", "(" * 200 + "m" + ")" * 200, "-" * 5000 + "m",
    "+".join(["m"] * 5000), "1" * 5000, "m**m**m**m**m**m", "9**9**9**9", "r[0]**(10**10)",
    "10**400", "1e400", "dot(v_S, v_S)[0]", "", "   ", "m;m", "[m]", "{m}", "m[0]",
]


@pytest.mark.parametrize("expr", HOSTILE_EXPRESSIONS, ids=lambda e: e[:24])
def test_hostile_conserved_expressions(expr) -> None:
    run = _with_meta(conserved={"q": expr}, mass=2.0)
    out = sandboxed(lambda: _report_lines(run), timeout=60)
    assert out.kind in ("value", "error"), f"{expr[:60]!r}: {out.kind} {out.value} {out.detail}"
    if out.kind == "value":
        line = [x for x in out.value if "conserved q" in x[0]]
        assert line and line[0][1] in ("fail", "skip", "pass"), line


_ATOMS = st.sampled_from(["m", "pi", "2", "0", "1e300", "r[0]", "v_S[1]", "dot(r, r)",
                          "norm(v_S)", "R[0, 1]", "t"])


@st.composite
def _expr(draw, depth: int = 0) -> str:
    if depth > 4 or draw(st.booleans()):
        return draw(_ATOMS)
    kind = draw(st.sampled_from(["bin", "un", "call"]))
    if kind == "bin":
        op = draw(st.sampled_from(["+", "-", "*", "/", "**"]))
        return f"({draw(_expr(depth + 1))}{op}{draw(_expr(depth + 1))})"
    if kind == "un":
        return f"-{draw(_expr(depth + 1))}"
    f = draw(st.sampled_from(["sqrt", "sin", "arccos", "abs", "tan"]))
    return f"{f}({draw(_expr(depth + 1))})"


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(expr=_expr())
def test_random_conserved_expressions(expr) -> None:
    run = _with_meta(conserved={"q": expr}, mass=2.0)
    out = sandboxed(lambda: _report_lines(run), timeout=60)
    assert out.kind in ("value", "error"), f"{expr!r}: {out.kind} {out.value} {out.detail}"


@pytest.mark.parametrize("key,value,word", [
    ("mass", "heavy", "mass"), ("integration", "dop853", "integration"),
    ("conserved", ["0.5*m"], "conserved"), ("inertia", [1, "a", 3], "inertia"),
    ("angular_momentum", "spin", "angular_momentum"), ("inertial", "yes", "inertial"),
])
def test_a_wrong_metadata_key_fails_the_metadata_line(key, value, word) -> None:
    rep = rotframes.check(_with_meta(**{key: value}), jobs=1)
    line = next(r for r in rep.results if r.name == "metadata")
    assert line.status == "fail" and word in str(line.detail), line
    assert not rep.ok
    clean = next(r for r in rotframes.check(BASE, jobs=1).results if r.name == "metadata")
    assert clean.status == "pass"
