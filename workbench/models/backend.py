"""The one place models dispatch between NumPy and CasADi.

Every model in ``workbench.models`` is written once with the functions below
and evaluated two ways: with NumPy arrays (vectorised over a population of
candidates) and with CasADi ``SX``/``MX`` symbols (exact derivatives for
gradient-based NLP solvers).

Shape conventions
-----------------
Scalars
    NumPy: a float or an array whose dimensions are *batch* dimensions, e.g.
    ``(n,)`` for a population of ``n`` candidates (arguments broadcast
    together). CasADi: a scalar symbol or expression.
Matrices
    NumPy: batch dimensions lead and the matrix is in the last two axes,
    ``(..., rows, cols)``; a constant matrix is plain 2-D and broadcasts.
    CasADi: an ordinary ``rows x cols`` matrix expression.
Quadrature nodes
    NumPy: nodes run along the last axis, ``(..., n_nodes)``. CasADi: a point
    is a scalar and its nodes a column ``(n_nodes, 1)``.

The Lyapunov solvers built on these are in :mod:`workbench.models.lyapunov`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np

_SYMBOLIC = (ca.SX, ca.MX)


# --------------------------------------------------------------------- dispatch
def is_symbolic(*xs: Any) -> bool:
    """True if any argument is a CasADi ``SX`` or ``MX`` expression."""
    for x in xs:
        if isinstance(x, _SYMBOLIC):
            return True
    return False


def _dispatch(numpy_fn: Callable[..., Any], casadi_fn: Callable[..., Any],
              doc: str) -> Callable[..., Any]:
    """A function that calls ``casadi_fn`` when any argument is symbolic, else ``numpy_fn``."""

    def fn(*args: Any) -> Any:
        return casadi_fn(*args) if is_symbolic(*args) else numpy_fn(*args)

    fn.__doc__ = doc
    return fn


exp = _dispatch(np.exp, ca.exp, "Elementwise exponential.")
sqrt = _dispatch(np.sqrt, ca.sqrt, "Elementwise square root (NaN, not an error, for negative NumPy input).")
sin = _dispatch(np.sin, ca.sin, "Elementwise sine.")
cos = _dispatch(np.cos, ca.cos, "Elementwise cosine.")
log = _dispatch(np.log, ca.log, "Elementwise natural logarithm.")
tan = _dispatch(np.tan, ca.tan, "Elementwise tangent.")
log1p = _dispatch(np.log1p, ca.log1p, "Elementwise ``ln(1 + x)``, accurate for small ``x``.")
tanh = _dispatch(np.tanh, ca.tanh, "Elementwise hyperbolic tangent.")
sinh = _dispatch(np.sinh, ca.sinh, "Elementwise hyperbolic sine.")
arctan = _dispatch(np.arctan, ca.atan, "Elementwise inverse tangent.")
arccos = _dispatch(np.arccos, ca.acos,
                   "Elementwise inverse cosine (NaN, not an error, outside [-1, 1] for NumPy input).")
maximum = _dispatch(np.maximum, ca.fmax, "Elementwise maximum (``casadi.fmax`` symbolically).")
minimum = _dispatch(np.minimum, ca.fmin, "Elementwise minimum (``casadi.fmin`` symbolically).")


def normal_cdf(x: Any) -> Any:
    """The standard normal CDF ``Φ(x) = (1 + erf(x / √2)) / 2``."""
    if is_symbolic(x):
        return 0.5 * (1.0 + ca.erf(x / np.sqrt(2.0)))
    from scipy.special import ndtr

    return ndtr(x)


def where(cond: Any, a: Any, b: Any) -> Any:
    """``a`` where ``cond`` holds, else ``b`` (``casadi.if_else`` symbolically)."""
    if is_symbolic(cond, a, b):
        return ca.if_else(cond, a, b)
    return np.where(cond, a, b)



# ------------------------------------------------------------------- quadrature
def gauss_legendre(n: int, a: float = -1.0, b: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Fixed ``n``-point Gauss–Legendre nodes and weights on ``[a, b]``.

    Exact for polynomials of degree ``2n - 1``. Returns 1-D arrays ``(nodes,
    weights)``; evaluate the integrand at ``nodes`` (NumPy: along the last
    axis; CasADi: as a column) and pass the values to :func:`integrate`.
    """
    x, w = np.polynomial.legendre.leggauss(n)
    half = 0.5 * (b - a)
    return a + half * (x + 1.0), half * w


def integrate(f_nodes: Any, weights: np.ndarray) -> Any:
    """Quadrature sum ``Σ w_i f(x_i)``.

    NumPy: ``f_nodes`` has shape ``(..., n_nodes)`` and the result ``(...)``.
    CasADi: ``f_nodes`` is a column ``(n_nodes, 1)`` and the result a scalar.
    """
    if is_symbolic(f_nodes):
        return ca.dot(ca.DM(np.asarray(weights, dtype=float)), f_nodes)
    return np.sum(np.asarray(f_nodes) * weights, axis=-1)


def lift(x: Any) -> Any:
    """A point quantity made to combine with values at quadrature nodes.

    NumPy: ``x[..., None]``, so batch dimensions lead and nodes follow.
    CasADi: unchanged (a scalar broadcasts over a node column).
    """
    return x if is_symbolic(x) else np.asarray(x, dtype=float)[..., None]


def node_column(nodes: np.ndarray, *like: Any) -> Any:
    """Fixed node values in the layout of :func:`integrate`.

    A ``casadi.DM`` column if any of ``like`` is symbolic, else the 1-D array.
    """
    return ca.DM(np.asarray(nodes, dtype=float)) if is_symbolic(*like) else np.asarray(nodes)


def newton(residual: Callable[[Any], Any], derivative: Callable[[Any], Any], x0: Any,
           iterations: int = 20) -> Any:
    """Scalar Newton iteration with a fixed iteration count.

    ``x <- x - r(x) / r'(x)`` ``iterations`` times, elementwise (NumPy: over a
    batch; CasADi: unrolled, so the root expression has exact derivatives).
    A zero derivative gives a zero step rather than a division error. No
    convergence test: pick ``iterations`` for the worst case in the domain and
    check the residual where it matters.
    """
    x = x0
    for _ in range(iterations):
        r, d = residual(x), derivative(x)
        if is_symbolic(x, r, d):
            x = x - ca.if_else(d == 0, 0, r / d)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                x = x - np.where(d == 0, 0.0, r / np.where(d == 0, 1.0, d))
    return x


# --------------------------------------------------------------------- matrices
def matrix(rows: Sequence[Sequence[Any]]) -> Any:
    """A matrix from nested rows of scalars.

    NumPy: the entries broadcast together to batch shape ``S`` and the result
    has shape ``S + (rows, cols)``. CasADi: a ``rows x cols`` expression.
    """
    flat = [v for row in rows for v in row]
    if is_symbolic(*flat):
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])
    shapes = {v.shape for v in flat if isinstance(v, np.ndarray) and v.ndim}
    if not shapes:  # all scalars: one plain matrix
        return np.array(rows, dtype=float)
    shape = shapes.pop() if len(shapes) == 1 else np.broadcast_shapes(*shapes)
    out = np.empty(shape + (len(rows), len(rows[0])))
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            out[..., i, j] = v
    return out


def columns(x: Any, n: int, what: str = "x") -> list[Any]:
    """The ``n`` components of a vector: the last axis of a NumPy batch ``(..., n)``, or the entries of a
    CasADi vector; ``ValueError`` naming ``what`` if it does not have ``n``."""
    if is_symbolic(x):
        if x.numel() != n:
            raise ValueError(f"{what}: {x.numel()} entries, expected {n}")
        return [x[i] for i in range(n)]
    x = np.asarray(x, dtype=float)
    if x.shape[-1:] != (n,):
        raise ValueError(f"{what}: last axis has shape {x.shape[-1:]}, expected ({n},)")
    return [x[..., i] for i in range(n)]


def stack_columns(parts: Sequence[Any]) -> Any:
    """The inverse of :func:`columns`: NumPy ``(..., n)`` (parts broadcast together), or a CasADi column."""
    if is_symbolic(*parts):
        return ca.vertcat(*parts)
    return np.stack(np.broadcast_arrays(*parts), axis=-1)


def to_casadi(x: Any) -> Any:
    """``x`` as a CasADi matrix (a symbolic expression unchanged)."""
    return x if is_symbolic(x) else ca.DM(np.asarray(x, dtype=float))


def mtimes(a: Any, b: Any) -> Any:
    """Matrix product, batched over leading dimensions in NumPy."""
    if is_symbolic(a, b):
        return ca.mtimes(to_casadi(a), to_casadi(b))
    return np.matmul(a, b)


def transpose(m: Any) -> Any:
    """Matrix transpose (the last two axes in NumPy)."""
    return m.T if is_symbolic(m) else np.swapaxes(m, -1, -2)


def entry(m: Any, i: int, j: int) -> Any:
    """Entry ``(i, j)`` of a matrix: a scalar (NumPy: an array of the batch shape)."""
    return m[i, j] if is_symbolic(m) else m[..., i, j]


def block(m: Any, rows: slice, cols: slice) -> Any:
    """Sub-matrix ``m[rows, cols]`` (of every batch element in NumPy)."""
    return m[rows, cols] if is_symbolic(m) else m[..., rows, cols]
