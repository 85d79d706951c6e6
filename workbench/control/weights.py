"""Transfer functions written as text in problem specs: ``"0.8*(s + 50)/(s + 500)"``.

Specs name the weights and targets of a control design as rational
expressions in ``s``. :func:`parse_transfer_function` reads one without
``eval``: the text is parsed to a Python syntax tree and only numbers, ``s``,
``+ - * /``, integer powers and parentheses are allowed; anything else is a
``ValueError`` saying what is allowed. :func:`parse_weight` also requires the
result to be proper and stable (:func:`workbench.control.interconnect.check_weight`).
"""

from __future__ import annotations

import ast

import control

from workbench.control.interconnect import check_weight

__all__ = ["parse_transfer_function", "parse_weight"]

ALLOWED = "numbers, s, + - * /, integer powers (**) and parentheses"
_s = control.tf("s")


def _build(node: ast.AST, text: str) -> control.TransferFunction | float:
    if isinstance(node, ast.Expression):
        return _build(node.body, text)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "s":
        return _s
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
        value = _build(node.operand, text)
        return value if isinstance(node.op, ast.UAdd) else -value
    if isinstance(node, ast.BinOp):
        left, right = _build(node.left, text), _build(node.right, text)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        if isinstance(node.op, ast.Div):
            if isinstance(right, float) and right == 0.0:
                raise ValueError(f"{text!r} divides by zero")
            return left / right
        if isinstance(node.op, ast.Pow) and isinstance(right, float) and right.is_integer() \
                and 0 <= right <= 20:
            out: control.TransferFunction | float = 1.0
            for _ in range(int(right)):
                out = out * left
            return out
    raise ValueError(f"{text!r} is not a rational function of s; allowed: {ALLOWED}")


def parse_transfer_function(text: str) -> control.TransferFunction:
    """The SISO transfer function a text such as ``"0.4*(s/0.45 + 1)/(s/150 + 1)"`` states.

    Parameters
    ----------
    text : str
        A rational expression in ``s`` (a plain number is a constant gain).

    Returns
    -------
    control.TransferFunction

    Raises
    ------
    ValueError
        If the text is not such an expression (naming what is allowed).

    Examples
    --------
    >>> float(parse_transfer_function("0.8*(s + 50)/(s + 500)").dcgain())
    0.08
    """
    if not isinstance(text, (str, int, float)) or isinstance(text, bool):
        raise ValueError(f"expected a transfer function such as \"0.8*(s + 50)/(s + 500)\", got {text!r}")
    source = str(text)
    try:
        tree = ast.parse(source.replace("^", "**"), mode="eval")
    except SyntaxError:
        raise ValueError(f"{source!r} is not a rational function of s; allowed: {ALLOWED}") from None
    value = _build(tree, source)
    return control.tf([value], [1.0]) if isinstance(value, float) else control.minreal(value, verbose=False)


def parse_weight(text: str, name: str = "weight") -> str:
    """Check that ``text`` states a proper, stable transfer function; return it unchanged.

    Raises
    ------
    ValueError
        If it is not a rational function of ``s``, or is improper or unstable.
    """
    check_weight(parse_transfer_function(text), name)
    return str(text)
