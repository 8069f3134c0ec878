"""Arithmetic expressions of a sweep spec's ``set`` entries, evaluated safely.

A parameter's value reaches the vehicle file through one or more ``set = [{path, value}]``
entries; ``value`` is a number or an expression such as ``"arm * cos(radians(30))"`` over the
parameters of the variant (by name), the constants ``pi`` and ``e``, and the functions of
:data:`FUNCTIONS`. Only numbers, names, ``+ - * / ** %``, unary ``+ -``, parentheses and calls
of those functions are read (Python's :mod:`ast`, never ``eval``): no attribute, subscript,
comparison, lambda or string can appear, and an expression is at most :data:`MAX_LENGTH`
characters long.
"""
from __future__ import annotations

import ast
import math
import operator

MAX_LENGTH = 500
"""Longest expression [characters]."""

FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
    "atan": math.atan, "atan2": math.atan2, "sqrt": math.sqrt, "exp": math.exp, "log": math.log,
    "radians": math.radians, "degrees": math.degrees, "abs": abs, "min": min, "max": max,
    "hypot": math.hypot,
}
CONSTANTS = {"pi": math.pi, "e": math.e}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.Pow: operator.pow, ast.Mod: operator.mod}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}


class ExpressionError(ValueError):
    """An expression that cannot be read or evaluated (the message says why, in one line)."""


def parse(text: str, names) -> ast.Expression:
    """The syntax tree of ``text``, checked: only the allowed forms, only ``names`` (the
    parameters), :data:`CONSTANTS` and :data:`FUNCTIONS`. Raises :class:`ExpressionError`."""
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"an expression is at most {MAX_LENGTH} characters, this one has {len(text)}")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ExpressionError("not an arithmetic expression (numbers, parameter names, + - * / ** %, "
                              f"and the functions {', '.join(FUNCTIONS)})") from None
    known = set(names) | set(CONSTANTS)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Expression, ast.Load, ast.operator, ast.unaryop)):
            continue
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            continue
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            continue
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            continue
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS \
                and not node.keywords:
            continue
        if isinstance(node, ast.Name):
            if node.id in known or node.id in FUNCTIONS:
                continue
            raise ExpressionError(f"unknown name {node.id!r}; use a parameter of the spec "
                                  f"({', '.join(sorted(names)) or 'none'}), pi or e")
        raise ExpressionError(f"{type(node).__name__} is not allowed in an expression (numbers, parameter "
                              f"names, + - * / ** %, and the functions {', '.join(FUNCTIONS)})")
    return tree


def evaluate(tree: ast.Expression, values: dict) -> float:
    """The value of a tree of :func:`parse` with the parameters ``values``; raises
    :class:`ExpressionError` (e.g. a division by zero, a domain error) or returns a finite float."""

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name):
            return values[node.id] if node.id in values else CONSTANTS[node.id]
        if isinstance(node, ast.BinOp):
            a, b = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Pow) and abs(b) > 1e3:
                raise ExpressionError(f"exponent {b:g} is too large")
            return _BINARY[type(node.op)](a, b)
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](ev(node.operand))
        return FUNCTIONS[node.func.id](*[ev(a) for a in node.args])

    try:
        out = float(ev(tree))
    except ExpressionError:
        raise
    except (ArithmeticError, ValueError, TypeError) as exc:
        raise ExpressionError(f"cannot be evaluated: {exc}") from None
    if not math.isfinite(out):
        raise ExpressionError(f"evaluates to {out}, not a finite number")
    return out
