"""Gradient NLP solvers, multi-start: CasADi/IPOPT and SciPy SLSQP.

Both run a local solver from seeded starting points (:func:`start_points`)
through one loop (:func:`multistart`) until the starts or the evaluation
budget run out, and keep the best final point: the feasible one with the
lowest ``sign * objective``, else the least infeasible one. Variables are
handed to the local solvers in box units ``u = (x - lower) / (upper - lower)``
so that variables of different units are equally well scaled.

How evaluations are counted
    IPOPT: its objective-function calls (CasADi's ``n_call_nlp_f``); gradient,
    constraint and Hessian calls at those points are not counted. SLSQP: the
    number of distinct points at which the model is evaluated (objective and
    constraints share one evaluation; exact derivatives at an evaluated point
    are free, finite differences cost ``n_var`` more). Neither count exceeds
    the budget (see :func:`ipopt_local` for how IPOPT is stopped).

Several objectives (IPOPT only): an ε-constraint sweep whose points are locally
strongly Pareto-optimal. The anchors minimise each objective alone
(multi-start); then objective 1 is minimised subject to
``objective_j <= ε_j`` (in minimisation sense) for every other objective, ε_j
on the ``points - 2`` interior values of an even grid from its worst anchor
value to its anchor minimum (the grid's ends are degenerate subproblems that
the anchors stand for), each warm-started from the previous grid point and
falling back to the seeded starts until one converges. A subproblem's
solution that the second-order sufficient conditions prove a strict local
minimiser (:func:`strict_minimum`) is locally strongly Pareto-optimal: a point
that dominates it would solve the subproblem as well. Any other solution may be
only weakly optimal (the objective is flat along a direction another objective
needs), so a lexicographic second stage (:func:`lexicographic_problem`)
minimises the other objectives, normalised by the payoff table's ranges, with
the subproblem's objective kept within :data:`LEX_TOL` of its range of the
first stage's value; its solution replaces the first stage's. The anchors so
refined form the payoff table of the ε grids. The feasible non-dominated
solutions are the front.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from workbench.problems.base import Constraint, Family, Objective, Output, Parameter, Problem
from workbench.result import IPOPT_ACCEPTABLE, Result, Status
from workbench.solvers.base import Option, SolverPreset, make_result, register, resolve_options
from workbench.solvers.certificate import CLAIM_TOL, KKT_TOL, ipopt_report, kkt, symbolic_or_reason
from workbench.solvers.history import Recorder, nondominated, violation

FRONT_TOL = 1e-8  # front points closer than this (relative to the front's extent) are one point
# A second lexicographic stage may give up this fraction of the first objective's payoff range: well
# above what IPOPT (tol 1e-10, the scaled KKT error) leaves in that objective, so the first stage's
# solution lies strictly inside the stage's bound (Slater's condition holds and the warm start is
# feasible), and well below what a front's figures or hypervolume resolve.
LEX_TOL = 1e-6

START_OPTIONS = {
    "starts": Option(8, "number of local solves, each from a seeded starting point", minimum=1),
    "sampling": Option("lhs", "how starting points are drawn within the bounds: Latin "
                              "hypercube ('lhs') or independent uniform ('uniform')",
                       choices=("lhs", "uniform")),
}


@dataclass
class LocalRun:
    """What one local solve returned."""

    u: np.ndarray  # final point, box units
    n_eval: int
    converged: bool
    out_of_budget: bool  # stopped by the iteration or evaluation limit
    message: str
    report: dict[str, Any] = field(default_factory=dict)  # solver's own certificate entries
    strict: bool = False  # proved a strict local minimiser (second-order sufficient conditions)
    acceptable: bool = False  # converged only to the solver's looser "acceptable" tolerances (IPOPT)


LocalSolver = Callable[[np.ndarray, int], LocalRun]  # (start in box units, budget left) -> run


def start_points(n_var: int, starts: int, sampling: str, seed: int) -> np.ndarray:
    """``(starts, n_var)`` starting points in box units from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    if sampling == "uniform":
        return rng.random((starts, n_var))
    strata = np.column_stack([rng.permutation(starts) for _ in range(n_var)])
    return (strata + rng.random((starts, n_var))) / starts


def to_x(problem: Problem, u: np.ndarray) -> np.ndarray:
    """Box units to SI values."""
    return problem.lower + (problem.upper - problem.lower) * np.clip(u, 0.0, 1.0)


def multistart(problem: Problem, starts: np.ndarray, local: LocalSolver, budget: int,
               recorder: Recorder, first_success: bool = False) -> LocalRun | None:
    """Run ``local`` from each start while ``recorder.n_eval < budget``; the best run.

    Each final point is evaluated once more with ``problem.evaluate`` (not
    counted: the local solver evaluated it already) so that every solver's
    point is judged by the same feasibility rule, and fed to ``recorder``
    (one history entry per start). With ``first_success`` the loop stops at
    the first start that converges to a feasible point.
    """
    best = None
    for u0 in starts:
        remaining = budget - recorder.n_eval
        if remaining <= 0:
            break
        run = local(u0, remaining)
        x = to_x(problem, run.u)
        ev = problem.evaluate(x[None, :])
        cv = violation(ev)
        if recorder.observe(x[None, :], ev.F, cv, n_eval=run.n_eval) or best is None:
            best = run
        if first_success and run.converged and cv[0] <= 0.0:
            break
    return best


def _certified(run: LocalRun, certificate: dict[str, Any]) -> Status | None:
    """What a local solve's final point is proved to be.

    ``"acceptable"`` when the solver stopped at its looser acceptable tolerances (IPOPT's
    ``Solved_To_Acceptable_Level``), even with a small KKT residual: it could not reach the
    tolerance it was asked for, which points to a degenerate or flat optimum. ``"optimal"`` when it
    converged and the KKT check does not contradict it (``kkt_residual <= CLAIM_TOL``), or the KKT
    certificate proves a first-order point (``kkt_residual <= KKT_TOL``). None otherwise.
    """
    if run.acceptable:
        return "acceptable"
    residual = certificate.get("kkt_residual")
    if residual is not None and residual <= KKT_TOL:
        return "optimal"
    return "optimal" if run.converged and (residual is None or residual <= CLAIM_TOL) else None


def _single(problem: Problem, preset: SolverPreset, seed: int, local: LocalSolver,
            options: dict[str, Any], note: str = "") -> Result:
    """Multi-start on a single-objective problem, finished with a KKT certificate."""
    recorder = Recorder(problem)
    starts = start_points(problem.n_var, options["starts"], options["sampling"], seed)
    best = multistart(problem, starts, local, preset.budget, recorder)
    x = recorder.best_x
    certificate = {**kkt(problem, x), **best.report}
    status: Status
    if not recorder.feasible:
        status = "infeasible"
    elif (proved := _certified(best, certificate)) is not None:
        status = proved
    else:
        status = "budget" if best.out_of_budget else "feasible"
    if best.converged and status == "feasible":
        note = "; ".join(n for n in (f"the KKT check at the point fails (residual "
                                     f"{certificate['kkt_residual']:.3g}): not certified optimal", note) if n)
    message = "; ".join(m for m in (best.message, note) if m)
    return make_result(problem, preset, seed, x=x, status=status,
                       n_evaluations=recorder.n_eval, history=recorder.history(),
                       certificate=certificate, message=message)


# -------------------------------------------------------------------- IPOPT
class IterationLimit(ca.Callback):
    """IPOPT iteration callback that asks IPOPT to stop after ``limit`` iterations.

    One solver then serves every limit: IPOPT is deterministic, so a solve
    stopped after ``k`` iterations follows the first ``k`` iterations of any
    longer solve from the same start.
    """

    def __init__(self, nx: int, ng: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng = nx, ng
        self.limit, self.calls = 0, 0
        self.construct("iteration_limit", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = {"f": 1, "x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng}
        size = n.get(ca.nlpsol_out(i), 0)
        return ca.Sparsity.dense(size) if size else ca.Sparsity(0, 0)

    def eval(self, arg: list[Any]) -> list[float]:
        self.calls += 1  # IPOPT calls it at iterations 0, 1, 2, ...
        return [1.0 if self.calls > self.limit else 0.0]


def ipopt_local(problem: Problem, tol: float, max_iter: int,
                second_order: bool = False) -> LocalSolver:
    """An IPOPT local solver for the single-objective ``problem`` (exact derivatives).

    Exact first and second derivatives; where the model provides first
    derivatives only (the closed-loop spectral abscissa of a control problem),
    IPOPT approximates the Hessian by limited-memory BFGS from the exact gradients.
    With ``second_order`` a converged run's ``strict`` says whether
    :func:`strict_minimum` proves its point a strict local minimiser (never with
    an approximate Hessian).

    The budget is kept exactly: a start whose solve would use more objective
    calls than remain is replayed, by bisection on the iteration limit, up to
    the last iteration that fits (IPOPT is deterministic, so the replay is the
    solve that stopped there; replays are not counted).
    """
    sym, reason = symbolic_or_reason(problem)
    if sym is None:
        raise ValueError(f"IPOPT needs exact derivatives: {reason}")
    ineq, eq = problem.constraint_rows()
    u = ca.MX.sym("u", problem.n_var)
    fgh = ca.Function("fgh", [sym.x], [problem.sign[0] * sym.f[0], sym.g, sym.h])
    f, g, h = fgh(ca.DM(problem.lower) + ca.DM(problem.upper - problem.lower) * u)
    lbg = np.r_[np.full(len(ineq), -np.inf), np.zeros(len(eq))]
    limit = IterationLimit(problem.n_var, len(ineq) + len(eq))
    opts = {"print_time": False, "show_eval_warnings": False, "iteration_callback": limit,
            "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": tol,
            "ipopt.max_iter": max_iter, "ipopt.bound_relax_factor": 0.0}
    nlp = {"x": u, "f": f, "g": ca.vertcat(g, h)}
    exact = True
    try:
        solver = ca.nlpsol("ipopt", "ipopt", nlp, opts)
    except RuntimeError as exc:  # a model with first derivatives only (an eigenvalue callback)
        if "Hessian generation failed" not in str(exc):
            raise
        solver = ca.nlpsol("ipopt", "ipopt", nlp, {**opts, "ipopt.hessian_approximation": "limited-memory"})
        exact = False

    def run(u0: np.ndarray, iterations: int) -> tuple[dict[str, Any], dict[str, Any]]:
        limit.limit, limit.calls = iterations, 0
        sol = solver(x0=u0, lbx=0.0, ubx=1.0, lbg=lbg, ubg=0.0)
        return sol, solver.stats()

    def local(u0: np.ndarray, remaining: int) -> LocalRun:
        sol, stats = run(u0, remaining - 1)
        if stats["n_call_nlp_f"] > remaining:  # bisect: fits after `lo` iterations, not `hi`
            lo, hi = 0, int(stats["iter_count"])
            sol, stats = run(u0, lo)
            while hi - lo > 1:
                mid = (lo + hi) // 2
                trial = run(u0, mid)
                if trial[1]["n_call_nlp_f"] <= remaining:
                    lo, (sol, stats) = mid, trial
                else:
                    hi = mid
        uu = np.clip(np.array(sol["x"], dtype=float).ravel(), 0.0, 1.0)
        status = str(stats["return_status"])
        report = ipopt_report(stats, uu, np.array(sol["lam_x"]), np.array(sol["g"]),
                              np.array(sol["lam_g"]), len(ineq))
        stopped = status == "User_Requested_Stop"
        acceptable = status == IPOPT_ACCEPTABLE
        converged = acceptable or status == "Solve_Succeeded"
        strict = (second_order and exact and converged
                  and strict_minimum(solver, uu, np.array(sol["lam_x"]), np.array(sol["lam_g"]),
                                     len(ineq)))
        return LocalRun(uu, int(stats["n_call_nlp_f"]), converged=converged,
                        out_of_budget=stopped or status == "Maximum_Iterations_Exceeded",
                        message="IPOPT: evaluation budget used" if stopped else f"IPOPT: {status}",
                        report={"ipopt": report}, strict=bool(strict), acceptable=acceptable)

    return local


def strict_minimum(solver: ca.Function, u: np.ndarray, lam_x: np.ndarray, lam_g: np.ndarray,
                   n_ineq: int) -> bool:
    """Whether IPOPT's solution ``u`` (box units) passes the second-order sufficient conditions.

    Nocedal & Wright (2006), *Numerical Optimization*, 2nd ed., Theorem 12.6: a
    KKT point at which the Hessian of the Lagrangian is positive definite on the
    critical cone is a strict local minimiser. The cone lies in the null space
    ``Z`` of the gradients of the equality rows and of the inequality rows and
    bounds whose multiplier exceeds ``KKT_TOL`` times the objective's scale
    ``max(1, |f|, ‖∇f‖∞)`` (the scale of the KKT residual), so the test asks
    ``λ_min(Zᵀ ∇²L Z) >`` the same threshold: sufficient, not necessary (a weakly
    active row left out only enlarges ``Z``), so a refused point may still be strict.

    Parameters
    ----------
    solver
        The CasADi IPOPT solver that found ``u`` (exact Hessian), whose own
        gradient, Jacobian and Hessian-of-the-Lagrangian functions are reused.
    u, lam_x, lam_g
        Solution and IPOPT's bound and row multipliers (``lam_g >= 0`` on the
        first ``n_ineq`` rows, ``g <= 0``; the rest are equalities).
    """
    f, grad = (np.array(v, dtype=float) for v in solver.get_function("nlp_grad_f")(u, []))
    jac = np.array(solver.get_function("nlp_jac_g")(u, [])[1], dtype=float).reshape(-1, len(u))
    triu = np.array(solver.get_function("nlp_hess_l")(u, [], 1.0, lam_g), dtype=float)
    hess = triu + triu.T - np.diag(np.diag(triu))
    threshold = KKT_TOL * max(1.0, abs(float(f.ravel()[0])), float(np.abs(grad).max(initial=0.0)))
    lam_g, lam_x = np.ravel(lam_g), np.ravel(lam_x)
    strong = np.r_[lam_g[:n_ineq] > threshold, np.ones(len(lam_g) - n_ineq, bool)]
    normals = np.vstack([jac[strong], np.eye(len(u))[np.abs(lam_x) > threshold]])
    if len(normals):
        _, s, vt = np.linalg.svd(normals)  # rows of vt past the rank span the null space
        z = vt[int((s > 1e-10 * s.max(initial=0.0)).sum()):].T
    else:
        z = np.eye(len(u))
    return z.shape[1] == 0 or float(np.linalg.eigvalsh(z.T @ hess @ z).min()) > threshold


def objective_bound(objective: Objective, limit: float) -> Constraint:
    """``sign * objective <= limit`` as a constraint on the objective's output."""
    if objective.sign > 0:
        return Constraint(objective.name, upper=float(limit), unit=objective.unit)
    return Constraint(objective.name, lower=float(-limit), unit=objective.unit)


def epsilon_problem(problem: Problem, eps: np.ndarray) -> Problem:
    """Minimise objective 1 subject to ``sign_j * objective_j <= eps_j`` for j >= 2."""
    extra = [objective_bound(o, e) for o, e in zip(problem.objectives[1:], eps)]
    return problem.with_objectives([problem.objectives[0]], extra)


@dataclass(frozen=True)
class WeightedSum(Family):
    """The outputs of ``inner`` and one more, :data:`OUTPUT` ``= Σ w_k · output_k``.

    A problem's objective names one output; this is how a scalarised objective
    (a lexicographic second stage's) becomes one, in NumPy and CasADi alike.
    """

    inner: Family
    weights: tuple[tuple[str, float], ...]  # (output name, weight)
    name: ClassVar[str] = "weighted_sum"
    description: ClassVar[str] = "a family's outputs and a weighted sum of some of them"
    OUTPUT: ClassVar[str] = "weighted_objectives"

    @property
    def parameters(self) -> tuple[Parameter, ...]:  # type: ignore[override]
        return self.inner.parameters

    @property
    def outputs(self) -> tuple[Output, ...]:  # type: ignore[override]
        return (*self.inner.outputs, Output(self.OUTPUT))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        out = dict(self.inner.model(values))
        out[self.OUTPUT] = sum(w * out[name] for name, w in self.weights)
        return out

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        return self.inner.domain(values, n, outputs)


def payoff_ranges(payoff: np.ndarray) -> np.ndarray:
    """Range of each column of a payoff table (minimisation sense); 1 where it has none."""
    span = np.ptp(payoff, axis=0)
    return np.where(span > 0, span, 1.0)


def lexicographic_problem(problem: Problem, sub: Problem, j: int, value: float,
                          ranges: np.ndarray) -> Problem:
    """The second stage of ``sub``, whose objective is ``problem``'s objective ``j``.

    Minimise ``Σ_{k≠j} sign_k f_k / r_k`` subject to ``sub``'s constraints and
    ``sign_j f_j <= sign_j value + LEX_TOL r_j``: lexicographic optimisation with
    a tolerance on the first level (Mavrotas 2009, Appl. Math. Comput. 213(2),
    builds the ε-constraint method's payoff table this way). With positive
    weights a dominating point would be feasible and lower the sum, so the
    solution is strongly Pareto-optimal up to ``LEX_TOL r_j`` in objective ``j``.
    """
    sign = problem.sign
    weights = tuple((o.name, float(sign[k] / ranges[k])) for k, o in enumerate(problem.objectives)
                    if k != j)
    bound = objective_bound(problem.objectives[j], sign[j] * value + LEX_TOL * ranges[j])
    return replace(sub, family=WeightedSum(problem.family, weights),
                   objectives=[Objective(WeightedSum.OUTPUT)], constraints=[*sub.constraints, bound])


@dataclass
class FrontPoint:
    """A feasible solution of one sweep subproblem."""

    x: np.ndarray
    F: np.ndarray  # raw objectives of the multi-objective problem at x
    subproblem: Problem  # the single-objective problem x solves (for its certificate)
    run: LocalRun
    second_stage: bool = False  # x solves the lexicographic second stage of a subproblem


def _sweep(problem: Problem, preset: SolverPreset, seed: int, options: dict[str, Any]) -> Result:
    """ε-constraint sweep of a problem with two or more objectives (see module docstring)."""
    total = Recorder(problem)
    starts = start_points(problem.n_var, options["starts"], options["sampling"], seed)
    found: list[FrontPoint] = []

    def solve_sub(sub: Problem, first: np.ndarray, first_success: bool,
                  second_order: bool = True) -> FrontPoint | None:
        """Multi-start on one subproblem; its solution if feasible."""
        rec = Recorder(sub)
        local = ipopt_local(sub, options["tol"], options["max_iter"], second_order)
        best = multistart(sub, first, local, preset.budget - total.n_eval, rec, first_success)
        if best is None:
            return None
        x = rec.best_x
        ev = problem.evaluate(x[None, :])
        total.observe(x[None, :], ev.F, violation(ev), n_eval=rec.n_eval, mark=False)
        return FrontPoint(x, ev.F[0], sub, best) if rec.feasible else None

    def refined(point: FrontPoint, j: int, ranges: np.ndarray) -> FrontPoint | None:
        """``point`` (solving objective ``j``'s subproblem) if it is proved a strict minimiser or
        did not converge, else its lexicographic second stage's solution (None if none)."""
        if not point.run.converged or point.run.strict:
            return point
        second = solve_sub(lexicographic_problem(problem, point.subproblem, j, point.F[j], ranges),
                           np.vstack([point.run.u, starts]), True, second_order=False)
        if second is not None:
            second.second_stage = True
        return second

    def record() -> None:
        total.front(np.array([p.F for p in found]))

    first = []
    for o in problem.objectives:
        first.append(solve_sub(problem.with_objectives([o]), starts, False))
        if first[-1] is not None:
            found.append(first[-1])
            record()
    solved = [(j, a) for j, a in enumerate(first) if a is not None]  # found[i] is solved[i]'s
    complete = len(solved) == problem.n_obj
    if solved:  # the second stages weigh the objectives by the first stages' payoff ranges
        ranges = payoff_ranges(np.array([a.F for _, a in solved]) * problem.sign)
        for i, (j, a) in enumerate(solved):
            final = refined(a, j, ranges)
            complete &= final is not None
            if final is not None and final is not a:
                found[i] = final
                record()
    if len(solved) == problem.n_obj:
        payoff = np.array([a.F for a in found]) * problem.sign  # lexicographic payoff table
        ranges = payoff_ranges(payoff)
        # both ends of each ε range are degenerate subproblems; the anchors stand for them
        grids = [np.linspace(payoff[:, j].max(), payoff[j, j], options["points"])[1:-1]
                 for j in range(1, problem.n_obj)]
        warm = solved[0][1].run.u
        for eps in itertools.product(*grids):
            if total.n_eval >= preset.budget:
                complete = False
                break
            point = solve_sub(epsilon_problem(problem, np.array(eps)), np.vstack([warm, starts]),
                              True)
            if point is None:
                continue
            if point.run.converged:
                warm = point.run.u
            final = refined(point, 0, ranges)
            complete &= final is not None
            found.append(final or point)
            record()
    return _front_result(problem, preset, seed, total, found, complete)


def _front_result(problem: Problem, preset: SolverPreset, seed: int, total: Recorder,
                  found: list[FrontPoint], complete: bool) -> Result:
    """The sweep's Result: the non-dominated feasible solutions, each with its KKT residual."""
    if not found:
        return make_result(problem, preset, seed, x=total.least_infeasible_x, status="infeasible",
                           n_evaluations=total.n_eval, history=total.history(),
                           message="no feasible point found")
    F = np.array([p.F for p in found])
    keep = nondominated(F * problem.sign, tol=FRONT_TOL * np.ptp(F, axis=0))
    front = [found[i] for i in keep[np.argsort(F[keep, 0])]]  # make_result's order
    certificates = [kkt(p.subproblem, p.x) for p in front]
    residuals = [c.get("kkt_residual") for c in certificates]
    status: Status
    if complete:  # every point proved optimal: "optimal"; some only to acceptable tolerances: "acceptable"
        proved = [_certified(p.run, c) for p, c in zip(front, certificates)]
        status = "feasible" if None in proved else "acceptable" if "acceptable" in proved else "optimal"
    else:
        status = "budget" if total.n_eval >= preset.budget else "feasible"
    finite = [r for r in residuals if r is not None]
    return make_result(problem, preset, seed, x=None, status=status, n_evaluations=total.n_eval,
                       history=total.history(), pareto_X=np.array([p.x for p in front]),
                       certificate={"kkt_residual": max(finite) if finite else None,
                                    "kkt_residuals": residuals},
                       message=f"ε-constraint sweep: {len(front)} front points from "
                               f"{len(found)} feasible subproblems, "
                               f"{sum(p.second_stage for p in found)} of them refined by a "
                               f"lexicographic second stage")


@register("casadi.ipopt", "CasADi + IPOPT interior point, exact derivatives, multi-start; "
          "ε-constraint sweep for several objectives", kind="gradient", multi_objective=True,
          options={**START_OPTIONS,
                   "tol": Option(1e-10, "IPOPT convergence tolerance (scaled NLP error)",
                                 minimum=0.0),
                   "max_iter": Option(3000, "IPOPT iteration limit per local solve", minimum=0),
                   "points": Option(21, "front points per secondary objective in the "
                                        "ε-constraint sweep, the two anchors included "
                                        "(several objectives only)", minimum=2)})
def ipopt(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """IPOPT from seeded starts; an ε-constraint front for two or more objectives."""
    options = resolve_options(preset)
    if problem.n_obj > 1:
        return _sweep(problem, preset, seed, options)
    return _single(problem, preset, seed, ipopt_local(problem, options["tol"], options["max_iter"]),
                   options)


# -------------------------------------------------------------------- SLSQP
class OutOfBudget(Exception):
    """The next evaluation would exceed the local solve's budget."""


class OutsideDomain(Exception):
    """The model is not finite (outside its domain) at a point the solver asked for."""


class PointOracle:
    """``sign * objective``, ``g``, ``h`` and their Jacobians at ``u`` (box units).

    Exact derivatives come from the CasADi form when ``exact`` is asked for and
    the family has one; otherwise forward differences, all ``n_var`` perturbed
    points in one vectorised ``problem.evaluate`` call. The last point's values
    and Jacobians are cached; each new point costs one evaluation (finite
    differences ``n_var`` more) and raises :class:`OutOfBudget` past the budget.
    """

    STEP = 1.49e-8  # forward-difference step in box units (≈ sqrt of machine epsilon)

    def __init__(self, problem: Problem, exact: bool) -> None:
        self.problem = problem
        self.width = problem.upper - problem.lower
        self.note = ""
        self._values = self._jacobians = None
        sym, reason = symbolic_or_reason(problem) if exact else (None, "")
        if sym is not None:
            u = ca.MX.sym("u", problem.n_var)
            fgh = ca.Function("fgh", [sym.x], [problem.sign[0] * sym.f[0], sym.g, sym.h])
            f, g, h = fgh(ca.DM(problem.lower) + ca.DM(self.width) * u)
            self._values = ca.Function("values", [u], [f, g, h])
            self._jacobians = ca.Function("jacobians", [u], [ca.gradient(f, u), ca.jacobian(g, u),
                                                             ca.jacobian(h, u)])
        elif exact:
            self.note = f"finite differences: {reason}"
        self.reset(0)

    def reset(self, budget: int) -> None:
        """Start a new local solve with ``budget`` evaluations."""
        self.budget, self.n_eval = budget, 0
        self._vkey: bytes | None = None  # the point whose values are cached in self._v
        self._jkey: bytes | None = None  # the point whose Jacobians are cached in self._j
        self._v: tuple[Any, np.ndarray, np.ndarray] = (0.0, np.zeros(0), np.zeros(0))
        self._j: tuple[Any, np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0), np.zeros(0))

    def _charge(self, n: int) -> None:
        if self.n_eval + n > self.budget:
            raise OutOfBudget
        self.n_eval += n

    def _numpy(self, U: np.ndarray) -> np.ndarray:
        """Rows ``[f, g..., h...]`` at points ``U`` with the NumPy model."""
        ev = self.problem.evaluate(to_x(self.problem, U))
        if (ev.domain > 0).any():
            raise OutsideDomain(next((r for r in ev.reasons if r), "outside the model's domain"))
        return np.column_stack([ev.F[:, :1] * self.problem.sign[0], ev.G, ev.H])

    def values(self, u: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Objective, inequality rows and equality rows at ``u``."""
        key = u.tobytes()
        if key != self._vkey:
            self._charge(1)
            if self._values is not None:
                row = np.concatenate([np.array(v, dtype=float).ravel() for v in self._values(u)])
            else:
                row = self._numpy(u[None, :])[0]
            if not np.isfinite(row).all():
                raise OutsideDomain("model output is not finite")
            self._vkey, self._v = key, self._split(row)
        return tuple(np.copy(a) for a in self._v)

    def jacobians(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gradient of the objective and Jacobians of the rows at ``u``."""
        key = u.tobytes()
        if key != self._jkey:
            f, g, h = self.values(u)  # the point itself: one evaluation if it is new
            if self._jacobians is not None:
                n = len(u)
                J = np.vstack([np.array(v, dtype=float).reshape(-1, n) for v in self._jacobians(u)])
            else:
                step = np.where(u + self.STEP <= 1.0, self.STEP, -self.STEP)
                self._charge(len(u))
                rows = self._numpy(u[None, :] + np.diag(step))
                J = ((rows - np.r_[f, g, h]) / step[:, None]).T
            if not np.isfinite(J).all():
                raise OutsideDomain("derivatives are not finite")
            self._jkey, self._j = key, self._split(J)
        return tuple(np.copy(a) for a in self._j)

    def _split(self, a: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray]:
        """Objective, inequality and equality parts, C-ordered.

        C-ordered because SciPy's SLSQP reads a strided gradient wrongly; the
        callers hand out copies so that nobody writing into them spoils the cache.
        """
        ng = len(self.problem.constraint_rows()[0])
        a = np.ascontiguousarray(a, dtype=float)
        return a[0], a[1:1 + ng], a[1 + ng:]


def slsqp_local(problem: Problem, oracle: PointOracle, ftol: float, maxiter: int) -> LocalSolver:
    """A SciPy SLSQP local solver over ``oracle`` (bounds 0..1 in box units)."""
    ineq, eq = problem.constraint_rows()
    constraints = []
    if ineq:
        constraints.append({"type": "ineq", "fun": lambda u: -oracle.values(u)[1],
                            "jac": lambda u: -oracle.jacobians(u)[1]})
    if eq:
        constraints.append({"type": "eq", "fun": lambda u: oracle.values(u)[2],
                            "jac": lambda u: oracle.jacobians(u)[2]})

    def local(u0: np.ndarray, remaining: int) -> LocalRun:
        oracle.reset(remaining)
        last = [np.array(u0, dtype=float)]
        try:
            from scipy.optimize import minimize  # on first use: the CLI starts without SciPy

            res = minimize(lambda u: oracle.values(u)[0], last[0],
                           jac=lambda u: oracle.jacobians(u)[0], method="SLSQP",
                           bounds=[(0.0, 1.0)] * problem.n_var, constraints=constraints,
                           callback=lambda uk: last.__setitem__(0, np.array(uk)),
                           options={"ftol": ftol, "maxiter": maxiter})
        except OutOfBudget:
            return LocalRun(last[0], oracle.n_eval, False, True, "SLSQP: evaluation budget used")
        except OutsideDomain as exc:
            return LocalRun(last[0], oracle.n_eval, False, False, f"SLSQP stopped: {exc}")
        return LocalRun(np.clip(res.x, 0.0, 1.0), oracle.n_eval, bool(res.success),
                        res.status == 9, f"SLSQP: {res.message}")

    return local


@register("scipy.slsqp", "SciPy SLSQP (sequential least squares QP), multi-start; exact "
          "gradients from CasADi when available", kind="gradient",
          options={**START_OPTIONS,
                   "ftol": Option(1e-10, "SLSQP precision goal on the objective", minimum=0.0),
                   "maxiter": Option(200, "SLSQP iteration limit per local solve", minimum=1),
                   "derivatives": Option("auto", "'auto': exact CasADi gradients when the "
                                                 "family has a CasADi form, else finite "
                                                 "differences; 'finite-differences': always FD",
                                         choices=("auto", "finite-differences"))})
def slsqp(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """SLSQP from seeded starts, exact or finite-difference gradients."""
    options = resolve_options(preset)
    oracle = PointOracle(problem, exact=options["derivatives"] == "auto")
    local = slsqp_local(problem, oracle, options["ftol"], options["maxiter"])
    return _single(problem, preset, seed, local, options, note=oracle.note)
