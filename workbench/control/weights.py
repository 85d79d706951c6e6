"""Transfer functions written as text in problem specs: ``"0.8*(s + 50)/(s + 500)"``.

Specs name the weights and targets of a control design as rational
expressions in ``s``. :func:`parse_transfer_function` reads one without
``eval``: the text is parsed to a Python syntax tree and only numbers, ``s``,
``+ - * /``, integer powers and parentheses are allowed. Before anything
reaches python-control (and SLICOT, which can loop for minutes on an infinite
coefficient) the text is bounded: at most :data:`MAX_LENGTH` characters,
parentheses nested at most :data:`MAX_DEPTH` deep, numerator and denominator
of degree at most :data:`MAX_ORDER` at every step of the arithmetic, and every
coefficient finite. Anything else is a one-line ``ValueError`` saying what is
wrong and what is allowed. :func:`parse_weight` also requires the result to be
proper and stable (:func:`check_weight`).
"""

from __future__ import annotations

import ast
import math

import control
import numpy as np

from workbench.messages import shown

__all__ = ["MAX_DEPTH", "MAX_LENGTH", "MAX_ORDER", "check_weight", "named_block", "parse_transfer_function",
           "parse_weight", "weight_of"]

#: Longest text accepted, characters.
MAX_LENGTH = 200
#: Deepest nesting of parentheses accepted.
MAX_DEPTH = 10
#: Highest degree of a numerator or denominator, also of every intermediate result.
MAX_ORDER = 10
ALLOWED = "numbers, s, + - * /, integer powers (**) and parentheses"

Rational = tuple[np.ndarray, np.ndarray]  # (numerator, denominator), coefficients from the highest power


def _finite(value: Rational, text: str) -> Rational:
    """``value`` without leading zeros, or ValueError if a coefficient is not finite, the denominator is 0
    or the order exceeds :data:`MAX_ORDER`."""
    num, den = (np.trim_zeros(p, "f") if np.any(p) else p[-1:] for p in value)
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ValueError(f"{shown(text)} has a coefficient that is not finite (overflow); "
                         "allowed: finite numbers")
    if not np.any(den):
        raise ValueError(f"{shown(text)} divides by zero")
    order = max(num.size, den.size) - 1
    if order > MAX_ORDER:
        raise ValueError(f"{shown(text)} has order {order}; allowed: numerator and denominator of "
                         f"degree at most {MAX_ORDER}")
    return num, den


def _power(base: Rational, exponent: Rational, text: str) -> Rational:
    """``base ** exponent`` for a whole-number exponent, its order checked before it is expanded."""
    (e_num, e_den), order = exponent, max(p.size for p in base) - 1
    k = e_num[0] / e_den[0] if e_num.size == e_den.size == 1 else math.nan
    if not (k >= 0 and float(k).is_integer()):
        raise ValueError(f"{shown(text)}: exponents must be whole numbers 0, 1, 2, ...")
    if order * k > MAX_ORDER:
        raise ValueError(f"{shown(text)} has order {order * k:.12g}; allowed: numerator and denominator of "
                         f"degree at most {MAX_ORDER}")
    if order == 0:  # a constant: one power (a large k overflows to inf, refused by the caller)
        return base[0] ** k, base[1] ** k
    num, den = np.ones(1), np.ones(1)
    for _ in range(int(k)):
        num, den = np.polymul(num, base[0]), np.polymul(den, base[1])
    return num, den


def _build(node: ast.AST, text: str) -> Rational:
    """The rational function a syntax tree of ``text`` states (ValueError for anything not allowed)."""
    if isinstance(node, ast.Expression):
        return _build(node.body, text)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        if not math.isfinite(node.value):  # 1e999 is read as inf
            raise ValueError(f"{shown(text)} has a number that is not finite (beyond ±1.8e308); "
                             "allowed: finite numbers")
        return np.array([float(node.value)]), np.ones(1)
    if isinstance(node, ast.Name) and node.id == "s":
        return np.array([1.0, 0.0]), np.ones(1)
    if isinstance(node, ast.Name) and node.id.lower() in ("inf", "infinity", "nan"):
        raise ValueError(f"{shown(text)}: {node.id} is not a finite number; allowed: finite numbers")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        num, den = _build(node.operand, text)
        return (num, den) if isinstance(node.op, ast.UAdd) else (-num, den)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)):
        (a, b), (c, d) = _build(node.left, text), _build(node.right, text)
        with np.errstate(over="ignore", invalid="ignore"):
            if isinstance(node.op, ast.Add):
                value = np.polyadd(np.polymul(a, d), np.polymul(c, b)), np.polymul(b, d)
            elif isinstance(node.op, ast.Sub):
                value = np.polysub(np.polymul(a, d), np.polymul(c, b)), np.polymul(b, d)
            elif isinstance(node.op, ast.Mult):
                value = np.polymul(a, c), np.polymul(b, d)
            elif isinstance(node.op, ast.Div):
                value = np.polymul(a, d), np.polymul(b, c)
            else:
                value = _power((a, b), (c, d), text)
        return _finite(value, text)
    raise ValueError(f"{shown(text)} is not a rational function of s; allowed: {ALLOWED}")


def _check_shape(text: str) -> None:
    """Refuse a text longer than :data:`MAX_LENGTH` or nested deeper than :data:`MAX_DEPTH`."""
    if len(text) > MAX_LENGTH:
        raise ValueError(f"{shown(text)} is {len(text)} characters long; allowed: at most {MAX_LENGTH}")
    depth = deepest = 0
    for char in text:
        depth += {"(": 1, ")": -1}.get(char, 0)
        deepest = max(deepest, depth)
    if deepest > MAX_DEPTH:
        raise ValueError(f"{shown(text)} nests parentheses {deepest} deep; allowed: at most {MAX_DEPTH}")


def parse_transfer_function(text: str) -> control.TransferFunction:
    """The SISO transfer function a text such as ``"0.4*(s/0.45 + 1)/(s/150 + 1)"`` states.

    Parameters
    ----------
    text : str
        A rational expression in ``s`` (a plain number is a constant gain), at
        most :data:`MAX_LENGTH` characters, parentheses nested at most
        :data:`MAX_DEPTH` deep, numerator and denominator (and every
        intermediate result) of degree at most :data:`MAX_ORDER`.

    Returns
    -------
    control.TransferFunction
        With common factors of numerator and denominator cancelled.

    Raises
    ------
    ValueError
        If the text is not such an expression, or a coefficient is not finite
        (one line naming what is wrong and what is allowed).

    Examples
    --------
    >>> float(parse_transfer_function("0.8*(s + 50)/(s + 500)").dcgain())
    0.08
    """
    if not isinstance(text, (str, int, float)) or isinstance(text, bool):
        raise ValueError(f"expected a transfer function such as \"0.8*(s + 50)/(s + 500)\", got {text!r}")
    source = str(text)
    _check_shape(source)
    try:
        tree = ast.parse(source.replace("^", "**"), mode="eval")
    except SyntaxError:
        raise ValueError(f"{shown(source)} is not a rational function of s; allowed: {ALLOWED}") from None
    num, den = _build(tree, source)
    return control.minreal(control.tf(num, den), verbose=False)


def check_weight(w: control.TransferFunction, name: str) -> control.StateSpace:
    """Return ``w`` as a state space, or raise ``ValueError`` if it is improper or unstable."""
    num = np.trim_zeros(np.atleast_1d(np.asarray(w.num[0][0], dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(w.den[0][0], dtype=float)), "f")
    if num.size > den.size:
        raise ValueError(
            f"{name} is not proper (numerator degree {num.size - 1} > denominator degree {den.size - 1})"
        )
    poles = np.roots(den) if den.size > 1 else np.zeros(0)
    if np.any(poles.real >= 0):
        worst = poles[np.argmax(poles.real)]
        raise ValueError(f"{name} is not stable (pole at {worst:.6g})")
    return control.ss(control.tf(num if num.size else [0.0], den))


def weight_of(text: str, name: str = "weight") -> control.TransferFunction:
    """The proper, stable transfer function ``text`` states (:func:`parse_transfer_function`, then
    :func:`check_weight`); ``ValueError`` (one line naming ``name``) otherwise."""
    tf = parse_transfer_function(text)
    check_weight(tf, name)
    return tf


def named_block(value: float | control.TransferFunction, inp: str, out: str) -> control.StateSpace:
    """A SISO transfer function, or a static gain, as a state space with its input and output named (a
    block of a ``control.interconnect``)."""
    sys = control.ss(value) if isinstance(value, control.TransferFunction) else control.ss([], [], [], value)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=[inp], outputs=[out])


def parse_weight(text: str, name: str = "weight") -> str:
    """Check that ``text`` states a proper, stable transfer function; return it unchanged.

    Raises
    ------
    ValueError
        If it is not a rational function of ``s`` (see :func:`parse_transfer_function`),
        or is improper or unstable.
    """
    weight_of(text, name)
    return str(text)
