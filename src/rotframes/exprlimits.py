"""The limits every expression evaluator of rotframes applies before it evaluates anything.

Two languages parse user text with :mod:`ast`: the conserved-quantity expressions of a log's
metadata (:mod:`rotframes.replay.expr`, float64 arithmetic) and the motions of the ``custom``
scenario (:mod:`rotframes.scenarios.custom`, exact sympy arithmetic).  Both go through
:func:`parse_limited`, so neither can be made to hang, to exhaust memory or to raise a
``RecursionError``: the text is at most :data:`MAX_LENGTH` characters, its syntax tree at most
:data:`MAX_DEPTH` deep (counted without recursion), and every power whose exponent is a
number has an exponent of at most :data:`MAX_EXPONENT` in magnitude (an exact power such as
``t**9**9**7`` would otherwise be expanded by sympy without end).
"""

from __future__ import annotations

import ast
from collections.abc import Callable

#: Longest expression, characters.
MAX_LENGTH = 2000
#: Deepest nesting of the syntax tree (``sin(sin(...))``, ``- - - t``), levels.
MAX_DEPTH = 40
#: Largest |exponent| of a power whose exponent is a number (``t**3``, ``x**-2``, ``2**0.5``).
MAX_EXPONENT = 1024


def short(expr: str) -> str:
    """``expr`` quoted, shortened to 60 characters for a one-line message."""
    return repr(expr) if len(expr) <= 60 else repr(expr[:57] + "...")


def depth(node: ast.AST, limit: int = MAX_DEPTH) -> int:
    """Depth of the tree below ``node``, counted iteratively, stopping past ``limit``.

    Parameters
    ----------
    node : ast.AST
        The root.
    limit : int, optional
        Stop counting once deeper than this.

    Returns
    -------
    int
        The depth (1 for a leaf), or the first value above ``limit``.
    """
    deepest, stack = 0, [(node, 1)]
    while stack:
        n, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > limit:
            return deepest
        stack.extend((c, d + 1) for c in ast.iter_child_nodes(n))
    return deepest


def _number(node: ast.AST) -> float | None:
    """The value of a numeric literal, with unary signs; None for anything else."""
    sign = 1.0
    while isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        sign = -sign if isinstance(node.op, ast.USub) else sign
        node = node.operand
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        try:
            return sign * float(node.value)
        except OverflowError:
            return float("inf")
    return None


def _value(node: ast.AST) -> complex | None:
    """The value of an exponent built of numbers only (float64, inf on overflow), else None."""
    v = _number(node)
    if v is not None:
        return v
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        x = _value(node.operand)
        return None if x is None else (-x if isinstance(node.op, ast.USub) else x)
    if isinstance(node, ast.BinOp):
        a, b = _value(node.left), _value(node.right)
        if a is None or b is None:
            return None
        try:
            if isinstance(node.op, ast.Add):
                return a + b
            if isinstance(node.op, ast.Sub):
                return a - b
            if isinstance(node.op, ast.Mult):
                return a * b
            if isinstance(node.op, ast.Div):
                return a / b
            if isinstance(node.op, ast.Pow):
                return a ** b
        except OverflowError:
            return float("inf")
        except (ZeroDivisionError, ValueError, TypeError):
            return None
    return None


def parse_limited(src: str, error: Callable[[str], Exception], what: str = "expression"
                  ) -> ast.Expression:
    """Parse ``src`` as one expression within the limits of this module.

    Parameters
    ----------
    src : str
        The expression's text.
    error : callable
        ``error(message)`` -> the exception to raise (each evaluator has its own type).
    what : str, optional
        How the message names the text.

    Returns
    -------
    ast.Expression
        The parsed tree (not yet checked against an evaluator's whitelist).

    Raises
    ------
    Exception
        ``error(...)``: longer than :data:`MAX_LENGTH`, a syntax error, deeper than
        :data:`MAX_DEPTH`, or a numeric exponent beyond :data:`MAX_EXPONENT`.
    """
    if len(src) > MAX_LENGTH:
        raise error(f"{what} {short(src)}: {len(src)} characters, more than {MAX_LENGTH}")
    try:
        tree = ast.parse(src, mode="eval")
    except SyntaxError as exc:
        raise error(f"{what} {short(src)}: syntax error ({exc.msg})") from None
    except (RecursionError, MemoryError, ValueError):
        raise error(f"{what} {short(src)}: nested too deeply") from None
    if depth(tree.body) > MAX_DEPTH:
        raise error(f"{what} {short(src)}: nested more than {MAX_DEPTH} deep")
    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            value = _value(node.right)
            if value is not None and not abs(value) <= MAX_EXPONENT:
                raise error(f"{what} {short(src)}: an exponent larger than {MAX_EXPONENT} "
                            f"({short(ast.unparse(node.right))})")
    return tree


__all__ = ["MAX_DEPTH", "MAX_EXPONENT", "MAX_LENGTH", "depth", "parse_limited", "short"]
