"""A safe evaluator for the conserved-quantity expressions a log's metadata declares.

``meta["conserved"] = {"energy": "0.5*m*dot(v_S, v_S) - m*g*rp[2]"}``: parsed with ``ast``,
never ``eval`` (the language is in docs/checks.md).  Every value carries an elementwise
magnitude bound, so the tolerance is relative to the size of the terms, not of their sum.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from rotframes.errors import RotframesError
from rotframes.exprlimits import MAX_DEPTH as LIMIT_DEPTH
from rotframes.exprlimits import MAX_EXPONENT as LIMIT_EXPONENT
from rotframes.exprlimits import MAX_LENGTH as LIMIT_LENGTH
from rotframes.exprlimits import parse_limited
from rotframes.exprlimits import short as _short


class ExpressionError(RotframesError, ValueError):
    """An expression in the metadata that cannot be evaluated."""


Val = tuple[Any, Any]  # (value, magnitude bound), numpy arrays or floats

#: The bounds of every evaluator (:mod:`rotframes.exprlimits`): longest expression accepted
#: (characters), deepest nesting of its syntax tree, largest numeric exponent.
MAX_LENGTH, MAX_DEPTH, MAX_EXPONENT = LIMIT_LENGTH, LIMIT_DEPTH, LIMIT_EXPONENT


def _dot(a: Val, b: Val) -> Val:
    return np.sum(a[0] * b[0], axis=-1), np.sum(a[1] * b[1], axis=-1)


def _cross(a: Val, b: Val) -> Val:
    mag = (np.linalg.norm(a[1], axis=-1) * np.linalg.norm(b[1], axis=-1))[..., None]
    return np.cross(a[0], b[0]), np.broadcast_to(mag, np.broadcast_shapes(
        np.shape(a[0]), np.shape(b[0])))


def _norm(a: Val) -> Val:
    return np.linalg.norm(a[0], axis=-1), np.linalg.norm(a[1], axis=-1)


def _unary(f: Callable[[Any], Any], lipschitz_one: bool = True) -> Callable[[Val], Val]:
    def g(a: Val) -> Val:
        return f(a[0]), (np.abs(a[1]) + 1.0) if lipschitz_one else np.abs(f(a[0])) + a[1]
    return g


def _sqrt(a: Val) -> Val:
    return np.sqrt(a[0]), np.sqrt(np.abs(a[1]))


def _arctan2(a: Val, b: Val) -> Val:
    return np.arctan2(a[0], b[0]), np.full(np.shape(np.arctan2(a[0], b[0])), math.pi)


FUNCTIONS: dict[str, Callable[..., Val]] = {
    "dot": _dot,
    "cross": _cross,
    "norm": _norm,
    "sqrt": _sqrt,
    "sin": _unary(np.sin),
    "cos": _unary(np.cos),
    "tan": _unary(np.tan, lipschitz_one=False),
    "arcsin": _unary(np.arcsin, lipschitz_one=False),
    "arccos": _unary(np.arccos, lipschitz_one=False),
    "arctan2": _arctan2,
    "abs": lambda a: (np.abs(a[0]), a[1]),
}


def evaluate(expr: str, names: Mapping[str, Any]) -> Val:
    """Evaluate ``expr`` over ``names`` (name -> array or float); (value, magnitude).

    Arithmetic is IEEE float64 throughout (an overflow gives inf, 0/0 gives nan: the
    caller judges non-finite values), and the expression's length, nesting and numeric
    exponents are bounded (:func:`rotframes.exprlimits.parse_limited`: :data:`MAX_LENGTH`,
    :data:`MAX_DEPTH`, :data:`MAX_EXPONENT`), so no expression can raise anything but
    :class:`ExpressionError`, or run long.

    Parameters
    ----------
    expr : str
        The expression (the language of docs/checks.md).
    names : Mapping of str to array or float
        Catalogue vectors (N, 3), ``R`` (N, 3, 3), scalars (N,), parameters.

    Returns
    -------
    value, magnitude : ndarray or float
        The value and its elementwise magnitude bound.

    Raises
    ------
    ExpressionError
        An unknown name, an unsupported construct, or an expression too long, too deep or
        with too large an exponent.
    """
    if not isinstance(expr, str):
        raise ExpressionError(f"expression {expr!r} is not a string")
    tree = parse_limited(expr, ExpressionError)
    try:
        with np.errstate(all="ignore"):
            return _eval(tree.body, names, _short(expr))
    except (ValueError, TypeError, IndexError, ArithmeticError) as exc:
        raise ExpressionError(f"expression {_short(expr)}: {exc}") from None


def _eval(node: ast.AST, names: Mapping[str, Any], expr: str) -> Val:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        try:
            value = np.float64(node.value)
        except OverflowError:  # an integer literal beyond float64
            value = np.float64(np.inf)
        return value, abs(value)
    if isinstance(node, ast.Name):
        if node.id not in names:
            raise ExpressionError(f"expression {expr}: unknown name {node.id!r}")
        v = names[node.id]
        if isinstance(v, np.ndarray) and v.ndim == 2 and v.shape[-1] == 3:
            # a vector's components carry the rounding of its size (they come from rotations)
            return v, np.broadcast_to(np.linalg.norm(v, axis=-1)[:, None], v.shape)
        if isinstance(v, np.ndarray) and v.ndim == 3:
            return v, np.ones_like(v)  # rotation matrix entries
        return v, np.abs(v)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v, m = _eval(node.operand, names, expr)
        return (-v if isinstance(node.op, ast.USub) else v), m
    if isinstance(node, ast.BinOp):
        a = _eval(node.left, names, expr)
        b = _eval(node.right, names, expr)
        if isinstance(node.op, ast.Add):
            return a[0] + b[0], a[1] + b[1]
        if isinstance(node.op, ast.Sub):
            return a[0] - b[0], a[1] + b[1]
        if isinstance(node.op, ast.Mult):
            return a[0] * b[0], a[1] * b[1]
        if isinstance(node.op, ast.Div):
            return a[0] / b[0], a[1] / np.abs(b[0])
        if isinstance(node.op, ast.Pow):
            if np.ndim(b[0]) != 0:
                raise ExpressionError(f"expression {expr}: exponent must be a number")
            return a[0] ** b[0], np.abs(a[1]) ** b[0]
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        f = FUNCTIONS.get(node.func.id)
        if f is None:
            raise ExpressionError(f"expression {expr}: unknown function {node.func.id!r}")
        args = [_eval(a, names, expr) for a in node.args]
        try:
            return f(*args)
        except (TypeError, ValueError) as exc:
            raise ExpressionError(f"expression {expr}: {node.func.id}: {exc}") from None
    if isinstance(node, ast.Subscript):
        v, m = _eval(node.value, names, expr)
        sl = node.slice
        items = sl.elts if isinstance(sl, ast.Tuple) else [sl]
        idx = []
        for it in items:
            if not (isinstance(it, ast.Constant) and isinstance(it.value, int)):
                raise ExpressionError(f"expression {expr}: subscripts must be integers")
            idx.append(it.value)
        key = (Ellipsis, *idx)
        try:
            return v[key], m[key]
        except (IndexError, TypeError):
            raise ExpressionError(f"expression {expr}: bad subscript {idx}") from None
    raise ExpressionError(f"expression {expr}: unsupported syntax "
                          f"{type(node).__name__}")
