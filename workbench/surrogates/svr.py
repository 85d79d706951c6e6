"""ε-support vector regression solved as its dual quadratic programme, the book's SVR model (Sec. 5.2.3).

Model
    ``f(x) = Σ_i (α_i - α_i*) K(x_i, x) + b`` (book Eqs. 5.17–5.19) over the inputs normalised to
    ``[-1, 1]`` by Eq. 5.32 with the training ranges (:class:`~.base.Scaling`); the output is not
    scaled, so ``ε`` and ``C`` are in the units of ``y``. Kernels as scikit-learn names them:
    ``linear`` ``⟨x, x'⟩`` (Eq. 5.10), ``rbf`` ``exp(-γ ‖x - x'‖²)`` and ``poly``
    ``(γ ⟨x, x'⟩ + coef0)^degree``; ``gamma="scale"`` is scikit-learn's ``1 / (d · Var(x_n))``.
Training
    Vapnik's ε-insensitive loss (Eq. 5.11) with the primal Eqs. 5.12–5.13 has the dual Eqs. 5.14–5.15
    (Smola & Schölkopf 2004, "A tutorial on support vector regression", *Stat. Comput.* 14, 199–222,
    Eq. 10). It is solved as the convex QP in ``z = (α, α*)``

        ``min ½ zᵀ P z + qᵀ z``,  ``P = [[K, -K], [-K, K]]``,  ``q = (ε - y, ε + y)``,
        ``0 ≤ z ≤ C``,  ``Σ_i (α_i - α_i*) = 0``,

    by OSQP (Stellato et al. 2020, "OSQP: an operator splitting solver for quadratic programs",
    *Math. Prog. Comp.* 12, 637–672) with ``eps_abs = eps_rel = 1e-9`` and solution polishing, which
    re-solves the KKT system of the active set it identified so that bounds hold exactly. The dual
    value reported is Eq. 5.14's maximum, ``-(½ zᵀ P z + qᵀ z)``.
Bias
    From the KKT conditions (Smola & Schölkopf 2004, Sec. 1.4): a free ``0 < α_i < C`` lies on the upper
    edge of the tube, ``b = y_i - g_i - ε``, a free ``0 < α_i* < C`` on the lower one,
    ``b = y_i - g_i + ε`` (``g_i = Σ_j (α_j - α_j*) K_ij``); ``b`` is their average. With no free
    multiplier the conditions only bound ``b`` to an interval and the midpoint is taken, as LIBSVM
    does (Chang & Lin 2011, "LIBSVM: a library for support vector machines", *ACM TIST* 2(3), Sec. 4.1.5).

Book typos, corrected here: Eq. 5.16 prints ``w = Σ (α_i* - α_i) x_i``; the sign that matches Eqs. 5.14 and
5.18 is ``w = Σ (α_i - α_i*) x_i``. The printed bias of Eqs. 5.16 and 5.20,
``b = -½ ⟨w, x_r + x_s⟩``, is the support-vector *classifier's* (one support vector of each class); it
does not hold for regression, whose ``b`` follows from the KKT conditions above.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

import casadi as ca
import numpy as np
import osqp
import scipy.sparse as sp

from workbench.surrogates.base import Scaling, check_inputs, check_outputs

__all__ = ["FREE", "KERNELS", "MAX_ROWS", "SVR", "Kernel", "fit_svr", "scale_gamma"]

KernelName = Literal["linear", "rbf", "poly"]
KERNELS: tuple[str, ...] = get_args(KernelName)
MAX_ROWS = 2000
"""Largest training set: the dual's Hessian ``P`` is a dense ``2n × 2n`` block matrix."""
FREE = 1e-6
"""A multiplier is free (or a point a support vector) when it is more than ``FREE · C`` from its bounds:
far above the polished solution's round-off and OSQP's ``1e-9`` tolerance."""
OSQP_SETTINGS = {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 200_000, "verbose": False}


@dataclass(frozen=True)
class Kernel:
    """A kernel ``K(a, b)`` over normalised inputs, named and parametrised as scikit-learn's."""

    name: KernelName
    gamma: float = 1.0
    degree: int = 3
    coef0: float = 0.0

    def __post_init__(self) -> None:
        if self.name not in KERNELS:
            raise ValueError(f"kernel {self.name!r}: allowed one of {', '.join(KERNELS)}")
        if not (np.isfinite(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma = {self.gamma!r}: allowed a finite number > 0 or 'scale'")
        if int(self.degree) != self.degree or self.degree < 1:
            raise ValueError(f"degree = {self.degree!r}: allowed an integer ≥ 1")
        if not np.isfinite(self.coef0):
            raise ValueError(f"coef0 = {self.coef0!r}: allowed a finite number")

    def matrix(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """``K(a_i, b_j)`` for the rows of ``A`` (``(n, d)``) and ``B`` (``(m, d)``), shape ``(n, m)``."""
        if self.name == "rbf":
            sq = np.sum(A**2, axis=1)[:, None] + np.sum(B**2, axis=1)[None, :] - 2.0 * A @ B.T
            return np.exp(-self.gamma * np.maximum(sq, 0.0))
        if self.name == "poly":
            return (self.gamma * A @ B.T + self.coef0) ** int(self.degree)
        return A @ B.T

    def symbolic(self, B: np.ndarray, x: Any) -> Any:
        """``K(b_j, x)`` as a CasADi column ``(m, 1)`` for the rows of ``B`` and a column ``x`` ``(d, 1)``."""
        if self.name == "rbf":
            diff = ca.repmat(ca.transpose(x), B.shape[0], 1) - ca.DM(B)
            return ca.exp(-self.gamma * ca.sum2(diff**2))
        if self.name == "poly":
            return (self.gamma * ca.mtimes(ca.DM(B), x) + self.coef0) ** int(self.degree)
        return ca.mtimes(ca.DM(B), x)


@dataclass(frozen=True)
class SVR:
    """A fitted ε-SVR (:func:`fit_svr`); satisfies :class:`~.base.Surrogate`.

    ``alpha``, ``alpha_star`` are the dual solution over all training rows (Eq. 5.15);
    ``support``, ``dual_coef`` the support vectors (normalised) and their ``α_i - α_i*``."""

    scaling: Scaling          #: Eq. 5.32 ranges of the training inputs
    kernel: Kernel
    C: float
    epsilon: float
    alpha: np.ndarray         #: ``(n,)`` multipliers of the upper tube edge
    alpha_star: np.ndarray    #: ``(n,)`` multipliers of the lower tube edge
    support_index: np.ndarray  #: rows of the training data with ``α_i - α_i* ≠ 0``
    support: np.ndarray       #: ``(m, d)`` normalised support vectors
    dual_coef: np.ndarray     #: ``(m,)`` ``α_i - α_i*`` (Eq. 5.18)
    bias: float               #: ``b`` of Eq. 5.17
    bias_from_free: bool      #: True: average over free multipliers; False: midpoint of the feasible interval
    dual_objective: float     #: maximum of Eq. 5.14

    differentiable = True

    @property
    def name(self) -> str:
        return f"svr {self.kernel.name} ({len(self.dual_coef)} SV)"

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Eq. 5.17–5.19 at the raw input rows of ``X`` (``(n, d)``), shape ``(n,)``."""
        Xn = self.scaling.forward(check_inputs(X, "X", self.support.shape[1]))
        return self.kernel.matrix(Xn, self.support) @ self.dual_coef + self.bias

    def expression(self, x: list[Any]) -> Any:
        """The kernel expansion of Eq. 5.19 as a CasADi expression of the ``d`` raw input scalars ``x``."""
        d = self.support.shape[1]
        if len(x) != d:
            raise ValueError(f"{len(x)} input scalars: allowed {d}, one per input of {self.name}")
        xn = ca.vertcat(*self.scaling.forward_symbolic(list(x)))
        if len(self.dual_coef) == 0:
            return 0.0 * xn[0] + self.bias
        return ca.dot(ca.DM(self.dual_coef), self.kernel.symbolic(self.support, xn)) + self.bias


def _bias(alpha: np.ndarray, alpha_star: np.ndarray, r: np.ndarray, C: float, epsilon: float
          ) -> tuple[float, bool]:
    """``b`` from the KKT conditions given ``r = y - g`` (module docstring), and whether it came from
    free multipliers."""
    tol = FREE * C
    free_up = (alpha > tol) & (alpha < C - tol)
    free_low = (alpha_star > tol) & (alpha_star < C - tol)
    if free_up.any() or free_low.any():
        return float(np.mean(np.r_[r[free_up] - epsilon, r[free_low] + epsilon])), True
    # α_i < C needs b ≥ r_i - ε and α_i* < C needs b ≤ r_i + ε; α_i > 0 caps, α_i* > 0 floors it.
    at_up, at_low = alpha > tol, alpha_star > tol
    lower = np.r_[r[~at_up] - epsilon, r[at_low] + epsilon]
    upper = np.r_[r[~at_low] + epsilon, r[at_up] - epsilon]
    return 0.5 * (float(lower.max()) + float(upper.min())), False


def scale_gamma(Xn: np.ndarray) -> float:
    """scikit-learn's ``gamma="scale"``: ``1 / (d · Var(x_n))`` over all entries of the normalised inputs
    ``Xn`` (``(n, d)``), or 1 when they do not vary."""
    var = float(np.var(Xn))
    return 1.0 / (Xn.shape[1] * var) if var > 0 else 1.0


def fit_svr(X: Any, y: Any, C: float = 1.0, epsilon: float = 0.1, kernel: KernelName = "rbf",
            gamma: float | Literal["scale"] = "scale", degree: int = 3, coef0: float = 0.0) -> SVR:
    """Fit an ε-SVR by solving its dual QP (Eqs. 5.14–5.15) with OSQP.

    Parameters
    ----------
    X, y
        Training data, finite, shapes ``(n, d)`` and ``(n,)`` with ``2 ≤ n ≤`` :data:`MAX_ROWS`.
    C
        Penalty on points outside the tube (Eq. 5.12), > 0.
    epsilon
        Half-width of the tube (Eq. 5.11), ≥ 0, in the units of ``y``.
    kernel, gamma, degree, coef0
        As scikit-learn's ``SVR`` (module docstring); ``gamma`` and ``coef0`` do not enter ``linear``.

    Returns
    -------
    SVR
        The support vectors, their coefficients, ``b`` and the dual value.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    RuntimeError
        When OSQP does not reach its tolerance within its iteration limit.
    """
    X = check_inputs(X, "X")
    n, d = X.shape
    y = check_outputs(y, "y", n)
    if not 2 <= n <= MAX_ROWS:
        raise ValueError(f"{n} training point(s): allowed 2 ≤ n ≤ {MAX_ROWS} (the dual has a dense 2n × 2n "
                         f"Hessian)")
    if not (np.isfinite(C) and C > 0):
        raise ValueError(f"C = {C!r}: allowed a finite number > 0")
    if not (np.isfinite(epsilon) and epsilon >= 0):
        raise ValueError(f"epsilon = {epsilon!r}: allowed a finite number ≥ 0")
    if kernel not in KERNELS:
        raise ValueError(f"kernel {kernel!r}: allowed one of {', '.join(KERNELS)}")
    scaling = Scaling.of(X)
    Xn = scaling.forward(X)
    if isinstance(gamma, str):
        if gamma != "scale":
            raise ValueError(f"gamma = {gamma!r}: allowed a finite number > 0 or 'scale'")
        gamma = scale_gamma(Xn)
    k = Kernel(kernel, float(gamma), degree, float(coef0))
    K = k.matrix(Xn, Xn)
    Kt = sp.triu(K, format="csc")
    P = sp.bmat([[Kt, sp.csc_matrix(-K)], [None, Kt]], format="csc")
    q = np.r_[epsilon - y, epsilon + y]
    A = sp.vstack([sp.identity(2 * n, format="csc"),
                   sp.csc_matrix(np.r_[np.ones(n), -np.ones(n)][None, :])], format="csc")
    lower = np.zeros(2 * n + 1)
    upper = np.r_[np.full(2 * n, float(C)), 0.0]
    solver = osqp.OSQP()
    solver.setup(P, q, A, lower, upper, **OSQP_SETTINGS)
    res = solver.solve(raise_error=False)
    if res.info.status != "solved":
        raise RuntimeError(f"OSQP stopped with status {res.info.status!r} after {res.info.iter} iterations")
    z = np.clip(res.x, 0.0, C)
    alpha, alpha_star = z[:n], z[n:]
    beta = alpha - alpha_star
    g = K @ beta
    bias, from_free = _bias(alpha, alpha_star, y - g, float(C), float(epsilon))
    sv = np.flatnonzero(np.abs(beta) > FREE * C)
    dual = float(-0.5 * beta @ g + y @ beta - epsilon * np.sum(alpha + alpha_star))
    return SVR(scaling=scaling, kernel=k, C=float(C), epsilon=float(epsilon), alpha=alpha,
               alpha_star=alpha_star, support_index=sv, support=Xn[sv], dual_coef=beta[sv], bias=bias,
               bias_from_free=from_free, dual_objective=dual)
