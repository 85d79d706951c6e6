"""What can be proved about a point: a solver-independent KKT check.

:func:`kkt` checks the first-order (Karush–Kuhn–Tucker) conditions of a
single-objective problem at any point ``x`` with exact CasADi derivatives, so
every solver's answer is judged the same way. Write the problem as

    minimise  f(x) = sign * objective(x)
    s.t.      g_i(x) <= 0,  h_j(x) = 0,  lower <= x <= upper

with ``g`` and ``h`` the normalised constraint rows of
:class:`workbench.problems.base.Problem`. Variables are measured in box units
``u = (x - lower) / (upper - lower)``, so the gradients compare across
variables with different units. The check

1. picks the *active set*: inequality rows with ``g_i >= -active_tol``, every
   equality row, and bounds with ``u_k <= active_tol`` or ``u_k >= 1 - active_tol``;
2. finds multipliers ``z >= 0`` (an equality row gets one for each sign) by
   non-negative least squares on ``∇f + Σ z_a ∇c_a = 0`` over the active set;
3. reports the stationarity residual
   ``kkt_residual = ‖∇f + Σ z_a ∇c_a‖∞ / max(1, |f(x)|, ‖∇f‖∞)``.

The residual is ≈ 0 at a stationary point and of order 1 far from one (at
most ``√n_var``); a KKT point also needs ``max_violation ≈ 0``.

:func:`ipopt_report` adds IPOPT's own view of its final iterate: its final
primal and dual infeasibility and barrier parameter from the iteration log,
and the complementarity of IPOPT's multipliers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.problems.base import Problem, Symbolic

ACTIVE_TOL = 1e-6  # a constraint row or bound within this (normalised) distance is active
KKT_TOL = 1e-6  # kkt_residual at or below this proves a first-order point (status "optimal")
# A solver's own "converged" is believed up to this kkt_residual: above it the independent check finds
# the point far from stationary (SLSQP stopping on its ftol 3 g short of a bound it has not reached:
# residual 0.5), and the run is "feasible", not "optimal". 1000 × KKT_TOL leaves room for the ordinary
# slack of a converged solve (SLSQP's 1e-6 … 1e-4 at a well-scaled optimum).
CLAIM_TOL = 1e-3
SYMBOLIC_ERRORS = (TypeError, NotImplementedError, RuntimeError, AttributeError)


def symbolic_or_reason(problem: Problem) -> tuple[Symbolic | None, str]:
    """The problem's CasADi form, or None and why the family has none."""
    try:
        return problem.symbolic(), ""
    except SYMBOLIC_ERRORS as exc:
        return None, f"no CasADi form ({type(exc).__name__}: {exc})"


def row_names(problem: Problem) -> tuple[list[str], list[str]]:
    """Names of the inequality and equality rows, e.g. ``"travel_3sigma <= 0.08"``."""
    ineq, eq = problem.constraint_rows()
    return ([f"{c.name} {kind} {limit:g}" for c, kind, limit, _ in ineq],
            [f"{c.name} == {limit:g}" for c, _, limit, _ in eq])


def kkt(problem: Problem, x: np.ndarray, active_tol: float = ACTIVE_TOL) -> dict[str, Any]:
    """KKT certificate of a single-objective ``problem`` at ``x``.

    Parameters
    ----------
    problem
        A problem with one objective and a CasADi form.
    x
        The point, length ``n_var``, in SI units.
    active_tol
        Distance (normalised rows, box units for bounds) within which a
        constraint counts as active.

    Returns
    -------
    dict
        ``kkt_residual`` (scaled, see the module docstring), ``stationarity``
        (the unscaled residual, objective units), ``gradient_norm``
        (``‖∇f‖∞`` in box units), ``max_violation`` (largest ``g``, ``|h|`` or
        bound excess, normalised), ``complementarity`` (``max |z_a c_a|``),
        ``active`` (names of the active rows and bounds), ``multipliers``
        (name -> value; equality multipliers are signed) and ``active_tol``.
        When there is no CasADi form or a value is not finite at ``x``,
        ``kkt_residual`` is None and ``message`` says why.

    Examples
    --------
    At the minimum of ``x² + y²`` subject to ``x + y >= 1`` the gradient
    ``(1, 1)`` is balanced by one multiplier of 1 on the active row, so
    ``kkt_residual`` is 0 and ``multipliers == {"s >= 1": 1.0}`` (``s = x + y``).
    """
    import casadi as ca

    sym, reason = symbolic_or_reason(problem)
    if sym is None:
        return {"kkt_residual": None, "message": reason}
    x = np.asarray(x, dtype=float).ravel()
    lower, upper = problem.lower, problem.upper
    width = upper - lower
    obj = problem.sign[0] * sym.f[0]
    fn = ca.Function("kkt", [sym.x], [obj, ca.gradient(obj, sym.x), sym.g,
                                      ca.jacobian(sym.g, sym.x), sym.h, ca.jacobian(sym.h, sym.x)])
    f, df, g, dg, h, dh = (np.array(v, dtype=float) for v in fn(x))
    if not all(np.isfinite(a).all() for a in (f, df, g, dg, h, dh)):
        return {"kkt_residual": None, "message": "objective, constraints or derivatives "
                                                 "not finite at x"}
    f, grad, g, h = float(f.ravel()[0]), df.ravel() * width, g.ravel(), h.ravel()
    dg, dh = dg.reshape(len(g), problem.n_var) * width, dh.reshape(len(h), problem.n_var) * width
    u = (x - lower) / width
    ineq_names, eq_names = row_names(problem)

    # active set: (name, column in box units, constraint value, sign of its multiplier)
    columns: list[tuple[str, np.ndarray, float, float]] = []
    columns += [(n, dg[i], g[i], 1.0) for i, n in enumerate(ineq_names) if g[i] >= -active_tol]
    for j, n in enumerate(eq_names):
        columns += [(n, dh[j], h[j], 1.0), (n, -dh[j], -h[j], -1.0)]
    eye = np.eye(problem.n_var)
    for k, v in enumerate(problem.variables):
        if u[k] <= active_tol:
            columns.append((f"{v.name} >= {v.lower:g}", -eye[k], -u[k], 1.0))
        if u[k] >= 1.0 - active_tol:
            columns.append((f"{v.name} <= {v.upper:g}", eye[k], u[k] - 1.0, 1.0))

    if columns:
        A = np.column_stack([c[1] for c in columns])
        from scipy.optimize import nnls  # on first use: the CLI starts without SciPy

        z, _ = nnls(A, -grad)
        residual = grad + A @ z
    else:
        z, residual = np.zeros(0), grad
    multipliers: dict[str, float] = {}
    for (name, _, _, sign), zi in zip(columns, z):
        multipliers[name] = multipliers.get(name, 0.0) + sign * float(zi)
    bound_excess = np.maximum(np.maximum(-u, u - 1.0), 0.0)
    stationarity = float(np.abs(residual).max(initial=0.0))
    return {
        "kkt_residual": stationarity / max(1.0, abs(f), float(np.abs(grad).max(initial=0.0))),
        "stationarity": stationarity,
        "gradient_norm": float(np.abs(grad).max(initial=0.0)),
        "max_violation": float(max(np.max(g, initial=0.0), np.abs(h).max(initial=0.0),
                                   bound_excess.max(initial=0.0))),
        "complementarity": float(max((abs(zi * c[2]) for c, zi in zip(columns, z)), default=0.0)),
        "active": list(dict.fromkeys(c[0] for c in columns)),
        "multipliers": multipliers,
        "active_tol": active_tol,
    }


def ipopt_report(stats: dict[str, Any], u: np.ndarray, lam_x: np.ndarray, g: np.ndarray,
                 lam_g: np.ndarray, n_ineq: int) -> dict[str, Any]:
    """IPOPT's own account of its final iterate.

    Parameters
    ----------
    stats
        ``solver.stats()`` of the CasADi IPOPT solver.
    u, lam_x
        Final iterate in box units (bounds 0 and 1) and its bound multipliers
        (negative at a lower bound, positive at an upper bound, CasADi's sign).
    g, lam_g
        Final constraint rows (the first ``n_ineq`` are ``<= 0``, the rest
        equalities) and their multipliers.

    Returns
    -------
    dict
        ``return_status``, ``iterations``, ``primal_infeasibility`` and
        ``dual_infeasibility`` (IPOPT's ``inf_pr`` / ``inf_du`` of the last
        iteration), ``barrier_parameter`` (its last ``mu``) and
        ``complementarity``: the largest ``|λ_i g_i|`` over inequality rows
        and ``|λ_k| × distance to the bound`` over bounds.
    """
    log = stats.get("iterations") or {}
    u, lam_x = np.ravel(u), np.ravel(lam_x)
    g, lam_g = np.ravel(g)[:n_ineq], np.ravel(lam_g)[:n_ineq]
    bound_gap = np.where(lam_x < 0, u, 1.0 - u)
    comp = max(np.abs(lam_g * g).max(initial=0.0), np.abs(lam_x * bound_gap).max(initial=0.0))
    last = {k: float(v[-1]) if len(v) else None for k, v in log.items()
            if k in ("inf_pr", "inf_du", "mu")}
    return {
        "return_status": str(stats.get("return_status", "")),
        "iterations": int(stats.get("iter_count", 0)),
        "primal_infeasibility": last.get("inf_pr"),
        "dual_infeasibility": last.get("inf_du"),
        "barrier_parameter": last.get("mu"),
        "complementarity": float(comp),
    }
