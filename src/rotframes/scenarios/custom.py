"""The custom scenario: any motion given as expressions of t (docs/scenarios.md, "custom").

The z-x-z Euler angles of S', b(t) and r'(t) or r(t) are strings checked node by node with
:mod:`ast` against a whitelist before sympy parses them (nothing else is ever evaluated),
differentiated exactly with ``sympy.diff`` and evaluated on the time grid with ``lambdify``.
"""

from __future__ import annotations

import ast
import math
import operator
import os
import stat
import tomllib
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy
from sympy.parsing.sympy_parser import auto_number, parse_expr

from rotframes.errors import ParameterError
from rotframes.exprlimits import MAX_LENGTH, parse_limited, short
from rotframes.kinematics import Array, ParticleMotion, to_S
from rotframes.run import Run
from rotframes.scenarios.base import Param, build_run, make_meta, register, stack3
from rotframes.scenarios.euler import EULER_DISPLAY, euler_frame

T = sympy.Symbol("t", real=True)

#: Whitelisted functions: name -> (sympy function, float evaluator for constant folding).
_FUNCTIONS: dict[str, tuple[Any, Callable[..., float]]] = {
    "sin": (sympy.sin, math.sin), "cos": (sympy.cos, math.cos), "tan": (sympy.tan, math.tan),
    "asin": (sympy.asin, math.asin), "acos": (sympy.acos, math.acos),
    "atan": (sympy.atan, math.atan), "atan2": (sympy.atan2, math.atan2),
    "arcsin": (sympy.asin, math.asin), "arccos": (sympy.acos, math.acos),
    "arctan": (sympy.atan, math.atan), "arctan2": (sympy.atan2, math.atan2),
    "sinh": (sympy.sinh, math.sinh), "cosh": (sympy.cosh, math.cosh),
    "tanh": (sympy.tanh, math.tanh), "asinh": (sympy.asinh, math.asinh),
    "acosh": (sympy.acosh, math.acosh), "atanh": (sympy.atanh, math.atanh),
    "exp": (sympy.exp, math.exp), "log": (sympy.log, math.log),
    "sqrt": (sympy.sqrt, math.sqrt),
}
_CONSTANTS: dict[str, tuple[Any, float]] = {"pi": (sympy.pi, math.pi), "E": (sympy.E, math.e)}
_BINOPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Pow: operator.pow,
}
_UNARY: dict[type, Callable[[float], float]] = {ast.USub: operator.neg, ast.UAdd: operator.pos}
#: Longest expression (the limits of every evaluator, :mod:`rotframes.exprlimits`).
MAX_EXPR_LENGTH = MAX_LENGTH
#: Largest TOML parameter file read (a motion specification is a few lines).
MAX_FILE_BYTES = 1 << 20

_EXAMPLE = {"euler": ("0.3*t", "0.7", "sin(t)"), "b": ("1", "0", "0.2*t**2"),
            "rp": ("1 - 0.1*t", "0", "0")}


def _check_node(node: ast.AST, where: str) -> float | None:
    """Reject anything but numbers, t, constants, + - * / **, unary ± and whitelisted calls.

    Returns the float value of a t-free subtree (so that constant overflow such as
    ``9**9**9**9`` is refused before sympy tries it), or None if it depends on t.
    """
    if isinstance(node, ast.Expression):
        return _check_node(node.body, where)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ParameterError(f"{where}: {node.value!r} is not a number")
        try:
            return _finite(float(node.value), where)
        except OverflowError:  # an integer literal beyond float64
            raise ParameterError(f"{where}: constant {short(str(node.value))} is not finite "
                                 "in float64") from None
    if isinstance(node, ast.Name):
        if node.id == "t":
            return None
        if node.id in _CONSTANTS:
            return _CONSTANTS[node.id][1]
        if node.id in _FUNCTIONS:
            raise ParameterError(f"{where}: function {node.id!r} must be called")
        raise ParameterError(f"{where}: unknown symbol {node.id!r} (only t, pi, E and "
                             f"the functions {', '.join(sorted(_FUNCTIONS))} are allowed)")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        left, right = _check_node(node.left, where), _check_node(node.right, where)
        if left is None or right is None:
            return None
        return _fold(lambda: _BINOPS[type(node.op)](left, right), where)
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        val = _check_node(node.operand, where)
        return None if val is None else _UNARY[type(node.op)](val)
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
            name = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
            raise ParameterError(f"{where}: function {name!r} is not allowed (allowed: "
                                 f"{', '.join(sorted(_FUNCTIONS))})")
        if node.keywords:
            raise ParameterError(f"{where}: keyword arguments are not allowed")
        args = [_check_node(a, where) for a in node.args]
        if any(a is None for a in args):
            return None
        fn = _FUNCTIONS[node.func.id][1]
        return _fold(lambda: fn(*args), where)
    raise ParameterError(f"{where}: {type(node).__name__} is not allowed in an expression "
                         f"({ast.unparse(node)!r})")


def _finite(val: float, where: str) -> float:
    if not math.isfinite(val):
        raise ParameterError(f"{where}: constant {val!r} is not finite")
    return val


def _fold(fn: Callable[[], Any], where: str) -> float:
    try:
        val = fn()
    except (OverflowError, ValueError, ZeroDivisionError, TypeError) as exc:
        raise ParameterError(f"{where}: a constant part cannot be evaluated ({exc})") from None
    if isinstance(val, complex):
        raise ParameterError(f"{where}: a constant part is complex ({val})")
    return _finite(float(val), where)


def parse_component(text: Any, where: str) -> sympy.Expr:
    """Parse one expression of t into a sympy expression.

    Parameters
    ----------
    text : str or float
        The expression (numbers, ``t``, ``pi``, ``E``, arithmetic, whitelisted functions).
    where : str
        What the expression is, for the error message.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ParameterError
        Anything outside the whitelist, a syntax error or a non-finite constant.
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise ParameterError(f"{where}: expected an expression string, got {text!r}")
    src = str(text).strip().replace("^", "**")
    if not src:
        raise ParameterError(f"{where}: empty expression")
    tree = parse_limited(src, ParameterError, f"{where}: expression")
    _check_node(tree, where)
    global_dict: dict[str, Any] = {"Integer": sympy.Integer, "Float": sympy.Float,
                                   "Rational": sympy.Rational}
    global_dict.update({k: v[0] for k, v in _FUNCTIONS.items()})
    global_dict.update({k: v[0] for k, v in _CONSTANTS.items()})
    try:
        expr = parse_expr(src, local_dict={"t": T}, global_dict=global_dict,
                          transformations=(auto_number,))
    except Exception as exc:  # noqa: BLE001  (sympy raises many types; the AST check passed)
        raise ParameterError(f"{where}: cannot parse {src!r} ({exc})") from None
    expr = sympy.sympify(expr)
    if expr.free_symbols - {T}:
        raise ParameterError(f"{where}: unknown symbols {expr.free_symbols - {T}}")
    if expr.has(sympy.I, sympy.zoo, sympy.oo, -sympy.oo, sympy.nan):
        raise ParameterError(f"{where}: {src!r} is not real and finite")
    return expr


def split_vector(value: Any, where: str) -> list[Any]:
    """Split a 3-vector of expressions given as a 3-tuple/list or one comma-separated string.

    Raises
    ------
    ParameterError
        Not exactly three components.
    """
    if isinstance(value, str):
        parts = _split_commas(value)
    elif isinstance(value, (tuple, list)):
        parts = list(value)
    else:
        raise ParameterError(f"{where}: expected 3 expressions, got {value!r}")
    if len(parts) != 3:
        raise ParameterError(f"{where}: expected 3 components, got {len(parts)} ({value!r})")
    return parts


def _split_commas(text: str) -> list[str]:
    """Split at top-level commas (``atan2(t, 1), 0, 1`` has three components)."""
    s = text.strip()
    if _outer_brackets(s):
        s = s[1:-1]
    parts: list[str] = []
    cur: list[str] = []
    depth = 0
    for ch in s:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return [p.strip() for p in parts]


def _outer_brackets(text: str) -> bool:
    s = text.strip()
    if len(s) < 2 or s[0] + s[-1] not in ("()", "[]"):
        return False
    depth = 0
    for i, ch in enumerate(s):
        depth += ch in "(["
        depth -= ch in ")]"
        if depth == 0 and i < len(s) - 1:
            return False
    return True


class _Vector:
    """Three sympy expressions of t with their first and second derivatives, on a grid."""

    def __init__(self, value: Any, where: str) -> None:
        self.where = where
        self.exprs = [parse_component(c, f"{where}[{i}]")
                      for i, c in enumerate(split_vector(value, where))]

    @property
    def is_zero(self) -> bool:
        return all(e == 0 for e in self.exprs)

    def evaluate(self, t: Array) -> tuple[Array, Array, Array]:
        """Evaluate the expressions and their exact first and second time derivatives.

        Parameters
        ----------
        t : (N,) float64
            Sample times, s.

        Returns
        -------
        x, x_d, x_dd : (N, 3) float64
            Values and first and second derivatives (units of the value, per s, per s²).

        Raises
        ------
        ParameterError
            A complex or non-finite value on the grid.
        """
        out = []
        for order in range(3):
            cols = []
            for i, e in enumerate(self.exprs):
                d = sympy.diff(e, T, order) if order else e
                cols.append(_lambdify(d, t, f"{self.where}[{i}]", order))
            out.append(stack3(*cols, t.shape[0]))
        return out[0], out[1], out[2]


def _lambdify(expr: sympy.Expr, t: Array, where: str, order: int) -> Array:
    fn = sympy.lambdify(T, expr, modules="numpy")
    with np.errstate(all="ignore"):
        val = np.asarray(fn(t))
    if np.iscomplexobj(val):
        raise ParameterError(f"{where}: complex values on the time grid")
    val = np.broadcast_to(val.astype(np.float64), t.shape)
    bad = ~np.isfinite(val)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        what = ("value", "first derivative", "second derivative")[order]
        raise ParameterError(f"{where}: non-finite {what} at t = {float(t[i])!r} ({expr})")
    return val


def _load_file(path: str) -> dict[str, Any]:
    where = f"custom: parameter file = {path!r}"
    try:
        # a regular file of bounded size only: a pipe or a device would never end
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise ParameterError(f"{where} is not a regular file")
            if info.st_size > MAX_FILE_BYTES:
                raise ParameterError(f"{where} has {info.st_size} bytes, more than "
                                     f"{MAX_FILE_BYTES}")
            data = tomllib.loads(fh.read(MAX_FILE_BYTES + 1).decode("utf-8"))
    except OSError as exc:
        raise ParameterError(f"{where} cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{where} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"custom: parameter file = {path!r} is not TOML ({exc})") from None
    unknown = set(data) - {"euler", "b", "rp", "r", "mass"}
    if unknown:
        raise ParameterError(f"custom: parameter file = {path!r}: unknown keys "
                             f"{sorted(unknown)}; valid: euler, b, rp, r, mass")
    return data


def _given(value: Any) -> bool:
    return not (value is None or (isinstance(value, str) and not value.strip()))


def resolve_motion(euler: Any, b: Any, rp: Any, r: Any, mass: float, file: Any
                   ) -> tuple[dict[str, Any], float]:
    """Resolve the motion specification: from the parameters, a TOML file, or the example.

    Returns
    -------
    spec : dict
        ``euler``, ``b`` and ``rp`` or ``r``, each a 3-vector of expressions.
    mass : float
        m, kg (a file's ``mass`` key wins).

    Raises
    ------
    ParameterError
        Both a file and parameters, both or neither of ``rp`` and ``r``, or a bad file.
    """
    spec = {k: v for k, v in (("euler", euler), ("b", b), ("rp", rp), ("r", r)) if _given(v)}
    if _given(file):
        if spec:
            raise ParameterError(f"custom: parameter file = {file!r} and parameters "
                                 f"{', '.join(sorted(spec))}: give the motion in one place")
        data = _load_file(str(file))
        spec = {k: v for k, v in data.items() if k != "mass"}
        if "mass" in data:
            m = data["mass"]
            if isinstance(m, bool) or not isinstance(m, (int, float)) or not (
                    math.isfinite(m) and m > 0):
                raise ParameterError(f"custom: parameter mass = {m!r} (from {file}) must be a "
                                     "finite number > 0")
            mass = float(m)
    elif not spec:
        spec = dict(_EXAMPLE)
    if "rp" in spec and "r" in spec:
        raise ParameterError("custom: parameters rp and r both given; give r' (rp, forward "
                             "problem) or r (inverse problem), not both")
    if "rp" not in spec and "r" not in spec:
        raise ParameterError("custom: parameter rp (r' in S' components) or r (r in S "
                             "components) is required")
    spec.setdefault("euler", ("0", "0", "0"))
    spec.setdefault("b", ("0", "0", "0"))
    return spec, mass


def _as_text(value: Any, where: str) -> list[str]:
    """Return the 3 components as strings, for the metadata."""
    return [str(v).strip() for v in split_vector(value, where)]


_VEC_DOC = "3 expressions of t, a 3-tuple or one comma-separated string"



#: The Euler angles of the given motion of S' (the same plot as euler-angles).
CUSTOM_DISPLAY = EULER_DISPLAY

@register(
    "custom",
    display=CUSTOM_DISPLAY,
    params=(
        Param("euler", "", "rad", f"z-x-z Euler angles φ, θ, ψ of S' (H.3.9): {_VEC_DOC}; "
              "default 0, 0, 0", kind="expr"),
        Param("b", "", "m", f"b(t), O to O', in S components: {_VEC_DOC}; default 0, 0, 0",
              kind="expr"),
        Param("rp", "", "m", f"r'(t) in S' components (forward problem): {_VEC_DOC}",
              kind="expr"),
        Param("r", "", "m", f"r(t) in S components (inverse problem, instead of rp): "
              f"{_VEC_DOC}", kind="expr"),
        Param("mass", 1.0, "kg", "particle mass m (a file's mass key wins)", positive=True),
        Param("file", "", "", "TOML file with keys euler, b, rp or r, mass (instead of the "
              "expression parameters)", kind="expr"),
    ),
    section="custom: App. H (H.3.9, H.4.4), §§6-7, (13.3.2a,b,d)",
    summary="any motion: Euler angles, b(t) and r'(t) or r(t) as expressions of t, "
            "differentiated exactly (sympy); with no input, a built-in example",
    t_end=3.0,
    steps=301,
)
def custom(t: Array, *, euler: Any, b: Any, rp: Any, r: Any, mass: float, file: Any) -> Run:
    """Simulate the custom motion given by expressions of t.

    R from the Euler angles (H.3.9), ω (H.4.4) and ω̇ from their exact sympy derivatives;
    b, ḃ_S, b̈_S from b(t); then the forward problem from r', v' = d/dt(r')', a' (S' components)
    or the inverse problem (13.3.2a,b,d) from r, v, a (S components).

    Parameters
    ----------
    t : (N,) float64
        Sample times, s.
    **params
        The registered parameters (units and meaning: docs/scenarios.md, "custom").

    Returns
    -------
    Run
    """
    spec, mass = resolve_motion(euler, b, rp, r, mass, file)
    ang, rate, acc = _Vector(spec["euler"], "custom: parameter euler").evaluate(t)
    boom = _Vector(spec["b"], "custom: parameter b")
    frame = euler_frame(tuple(ang.T), tuple(rate.T), tuple(acc.T), *boom.evaluate(t))
    problem = "forward" if "rp" in spec else "inverse"
    key = "rp" if problem == "forward" else "r"
    x, x_d, x_dd = _Vector(spec[key], f"custom: parameter {key}").evaluate(t)
    if problem == "forward":
        motion = ParticleMotion(to_S(frame.R, x), to_S(frame.R, x_d), to_S(frame.R, x_dd))
    else:
        motion = ParticleMotion(x, x_d, x_dd)
    params: dict[str, Any] = {k: _as_text(v, k) for k, v in spec.items()}
    params["mass"] = mass
    if _given(file):
        params["file"] = str(file)
    meta = make_meta(params, mass=mass,
                     special_case="SC1+SC2" if boom.is_zero else "SC2", inertial=True,
                     problem=problem, conserved={})
    scalars = {"phi": ang[:, 0], "theta": ang[:, 1], "psi": ang[:, 2]}
    return build_run(t, frame, motion, meta, problem=problem, scalars=scalars)
