"""A small whitelisted expression language for problem files.

Problem files write dimensions such as ``alpha_16 - 2*pi/3`` or ``theta_11 + u_2``.
They are parsed with :mod:`ast` into a tree of our own and only these constructs are
accepted: numbers, names, ``+ - * / **``, unary minus/plus, parentheses, the constant
``pi`` and the functions ``sin cos tan sqrt``.  Nothing is ever evaluated by Python;
:meth:`Expr.build` walks the tree and combines values supplied by the caller (floats or
CasADi symbols).

Arithmetic on numbers is checked: constant sub-expressions are folded when the text is
parsed, and a number that overflows, a division by zero, a negative base to a fractional
power or a non-finite result (``1/0``, ``9**9**9**9``, ``sqrt(-1)``, a 400-digit literal)
is an :class:`~casadi_pm.errors.ExpressionError` naming the key path, at parse time for
constants and when the expression is evaluated with numbers (the model's size estimate at
the initial design) otherwise.  Symbolic (CasADi) operands are left to CasADi.
"""

from __future__ import annotations

import ast
import math
import numbers
import re
from dataclasses import dataclass, field

import casadi as ca

from ..errors import ExpressionError

MAX_LENGTH = 400
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
CONSTANTS = {"pi": math.pi}
FUNCTIONS = {"sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "sqrt": ca.sqrt}
RESERVED = set(CONSTANTS) | set(FUNCTIONS)
_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_UNARY = {ast.USub: "-", ast.UAdd: "+"}


@dataclass(frozen=True)
class Expr:
    """A parsed expression: ``text`` as written, ``tree`` as nested tuples."""

    text: str
    tree: tuple
    path: str = field(default="", compare=False)  # YAML key path, for evaluation errors

    @property
    def names(self) -> frozenset:
        """Every free name the expression refers to (constants excluded)."""
        out: set = set()
        _collect(self.tree, out)
        return frozenset(out)

    @property
    def is_constant(self) -> bool:
        return not self.names

    def build(self, env):
        """Combine values from ``env`` (name -> float or CasADi expression); arithmetic on
        numbers that fails or is not finite raises an ExpressionError at ``path``."""
        try:
            return _build(self.tree, env)
        except _NumericError as exc:
            known = {n: env[n] for n in sorted(self.names) if _is_number(env.get(n))}
            at = f" with {', '.join(f'{n} = {v:.6g}' for n, v in known.items())}" if known else ""
            raise ExpressionError(self.path, f"{self.text!r} cannot be evaluated{at}: {exc}") from None

    def value(self, env=None) -> float:
        """Numeric value; every name must map to a number in ``env``."""
        return float(self.build(env or {}))


def resolve_all(exprs, env):
    """Add every expression of ``exprs`` (name -> Expr) to ``env``, dependencies first.

    The spec layer has ruled out cycles and undefined names, so this terminates."""
    pending = dict(exprs)
    while pending:
        for name, e in list(pending.items()):
            if e.names <= set(env):
                env[name] = e.build(env)
                del pending[name]
    return env


def parse(source, path="") -> Expr:
    """Parse a number or an expression string; errors carry the YAML key ``path``."""
    if isinstance(source, bool) or source is None:
        raise ExpressionError(path, f"expected a number or an expression, found {source!r}")
    if isinstance(source, (int, float)):
        value = _literal(source, path, repr)
        return Expr(repr(value) if isinstance(source, float) else str(source), ("num", value), path)
    if not isinstance(source, str):
        raise ExpressionError(
            path, f"expected a number or an expression, found {type(source).__name__} {_short(source)}"
        )
    text = source.strip()
    if not text:
        raise ExpressionError(path, "expected an expression, found an empty string")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(path, f"expression longer than {MAX_LENGTH} characters")
    try:
        node = ast.parse(text, mode="eval").body
    except SyntaxError as exc:
        raise ExpressionError(path, f"cannot parse expression {text!r}: {exc.msg}") from None
    except (ValueError, RecursionError, MemoryError) as exc:  # e.g. a literal beyond int/str limits
        raise ExpressionError(path, f"cannot parse expression {text!r}: {exc}") from None
    tree = _convert(node, text, path)
    try:
        tree = _fold(tree)
    except _NumericError as exc:
        raise ExpressionError(path, f"{text!r} cannot be evaluated: {exc}") from None
    return Expr(text, tree, path)


class _NumericError(ArithmeticError):
    """Arithmetic on numbers inside an expression failed or left the finite reals."""


def _short(x, limit=80) -> str:
    """repr(x) cut to ``limit`` characters; a huge integer by its size (repr could be slow or refused)."""
    if isinstance(x, int) and x.bit_length() > 200:
        return f"an integer of about {int(x.bit_length() * 0.30103)} digits"
    r = repr(x)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def _literal(value, path, show=repr) -> float:
    """A finite float from an int or float literal, or an ExpressionError."""
    try:
        out = float(value)
    except OverflowError:
        raise ExpressionError(path, f"expected a finite number, found {_short(value)} (too large)") from None
    if not math.isfinite(out):
        raise ExpressionError(path, f"expected a finite number, found {show(value)}")
    return out


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _checked(v):
    if isinstance(v, complex):
        raise _NumericError("a negative number to a fractional power is not real")
    if not math.isfinite(v):
        raise _NumericError(f"the result is {v} (not a finite number)")
    return v


def _number_op(op, a, b):
    try:
        a, b = float(a), float(b)
        if op == "+":
            return _checked(a + b)
        if op == "-":
            return _checked(a - b)
        if op == "*":
            return _checked(a * b)
        if op == "/":
            return _checked(a / b)
        return _checked(a**b)
    except ZeroDivisionError:
        raise _NumericError("division by zero" if op == "/" else "zero to a negative power") from None
    except OverflowError:
        raise _NumericError("the result overflows (beyond about 1.8e308)") from None


def _number_call(name, v):
    try:
        return _checked(float(FUNCTIONS[name](float(v))))
    except _NumericError:
        raise _NumericError(f"{name}({v:.6g}) is not a finite real number") from None


def _fold(tree):
    """The tree with every constant sub-expression replaced by its (checked) value."""
    kind = tree[0]
    if kind in ("num", "name"):
        return tree
    if kind == "un":
        inner = _fold(tree[2])
        if inner[0] == "num":
            return ("num", -inner[1] if tree[1] == "-" else inner[1])
        return ("un", tree[1], inner)
    if kind == "call":
        inner = _fold(tree[2])
        if inner[0] == "num":
            return ("num", _number_call(tree[1], inner[1]))
        return ("call", tree[1], inner)
    a, b = _fold(tree[2]), _fold(tree[3])
    if tree[1] == "/" and b == ("num", 0.0):  # x/0 is never a dimension, whatever x is
        raise _NumericError("division by zero")
    if a[0] == "num" and b[0] == "num":
        return ("num", _number_op(tree[1], a[1], b[1]))
    return ("bin", tree[1], a, b)


def _convert(node, text, path):
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(
                path, f"in {text!r}: only numbers are allowed as literals, found {_short(node.value)}"
            )
        return ("num", _literal(node.value, path, lambda v: f"{v} in {text!r}"))
    if isinstance(node, ast.Name):
        if node.id in CONSTANTS:
            return ("num", CONSTANTS[node.id])
        if node.id in FUNCTIONS:
            raise ExpressionError(path, f"in {text!r}: function {node.id!r} used without an argument")
        return ("name", node.id)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return ("bin", _BINARY[type(node.op)], _convert(node.left, text, path), _convert(node.right, text, path))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return ("un", _UNARY[type(node.op)], _convert(node.operand, text, path))
    if isinstance(node, ast.Call):
        fname = node.func.id if isinstance(node.func, ast.Name) else None
        if fname not in FUNCTIONS or node.keywords or len(node.args) != 1:
            allowed = ", ".join(sorted(FUNCTIONS))
            raise ExpressionError(path, f"in {text!r}: only one-argument calls of {allowed} are allowed")
        return ("call", fname, _convert(node.args[0], text, path))
    what = type(node).__name__
    raise ExpressionError(
        path, f"in {text!r}: {what} is not allowed; use numbers, names, + - * / **, parentheses, pi, sin/cos/tan/sqrt"
    )


def _collect(tree, out):
    kind = tree[0]
    if kind == "name":
        out.add(tree[1])
    elif kind == "bin":
        _collect(tree[2], out)
        _collect(tree[3], out)
    elif kind in ("un", "call"):
        _collect(tree[2], out)


def _build(tree, env):
    kind = tree[0]
    if kind == "num":
        return tree[1]
    if kind == "name":
        return env[tree[1]]
    if kind == "un":
        v = _build(tree[2], env)
        return -v if tree[1] == "-" else v
    if kind == "call":
        v = _build(tree[2], env)
        if _is_number(v):
            return _number_call(tree[1], v)
        return FUNCTIONS[tree[1]](v)
    op, a, b = tree[1], _build(tree[2], env), _build(tree[3], env)
    if _is_number(a) and _is_number(b):
        return _number_op(op, a, b)
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if op == "/":
        return a / b
    return a**b
