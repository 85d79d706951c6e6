"""The verdict at the top of a comparison report: the answer and what to distrust, as plain data.

:func:`verdict` reads the problem, the runs and the statistics of
:mod:`workbench.report.statistics` and returns a :class:`Verdict`: the best
result and how it is certified, each solver's success rate and evaluations
(and wall time) to target as ratios to the fastest solver's, the optimum's
variables and objective against the baseline, the active constraints and
bounds, and warnings. For several objectives it lists each solver's front
size, hypervolume gap and IGD to the reference ε-constraint front.

Engineering limits are the families' own: an ``Output`` declares its
:class:`~workbench.problems.base.EngineeringLimit` (``workbench/problems/base.py``),
and the verdict flags the best design outside one that the spec does not bound.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.problems.base import Problem, Variable
from workbench.report import statistics
from workbench.report.formatting import display_unit, format_number, scaled
from workbench.result import IPOPT_ACCEPTABLE, Result
from workbench.solvers.certificate import KKT_TOL

BOUND_RTOL = 1e-6  # a variable this close (relative to its range) to a bound is "at bound"
# Successful runs whose x differ by more than this share of a variable's range reach the best value at
# clearly different points. Success is 1e-4 (relative) in f; at a quadratic minimum of curvature
# ~|f| / range² that allows x within ~sqrt(2e-4) = 1.4 % of the range, so 5 % is beyond tolerance.
NON_UNIQUE_SPREAD = 0.05
# An "optimal" run this far (relative) from the best known value stopped at another optimum: 100 x the
# success tolerance, so a run just outside the tolerance is not called a local optimum.
FAR_RTOL = 100 * statistics.RTOL


@dataclass(frozen=True)
class Flag:
    """One thing the reader should not take on trust: ``kind`` (a short key) and a sentence."""

    kind: str  # "non-unique", "acceptable-exit", "optimal-far", "at-bound", "engineering-limit"
    text: str


@dataclass(frozen=True)
class BestLine:
    """The best result: the run the page shows and how its value is backed."""

    solver: str
    seed: int
    value: float | None  # the (first) objective; None for several objectives
    objective: str
    certificate: str  # "KKT-certified", "acceptable-level exit", "gradient, not certified",
    #                   "metaheuristic only", "controller design"
    kkt_residual: float | None


@dataclass(frozen=True)
class SolverLine:
    """One solver's success and cost to target, as ratios to the fastest successful solver's."""

    solver: str
    n_runs: int
    success_rate: float
    evaluations: float | None  # median evaluations to target over successful runs
    evaluations_ratio: float | None
    time_s: float | None  # median wall time of the successful runs
    time_ratio: float | None


@dataclass(frozen=True)
class ValueLine:
    """A variable or objective at the optimum, its baseline and the change in per cent."""

    name: str
    unit: str
    value: float | None
    baseline: float | None
    change_pct: float | None
    at_bound: str | None = None  # "lower", "upper" or None (variables only)


@dataclass(frozen=True)
class FrontLine:
    """One solver's fronts against the reference ε-constraint front (several objectives)."""

    solver: str
    n_runs: int
    front_size: float | None  # median number of points over runs with a front
    hv_gap: float | None  # median
    igd: float | None  # median


@dataclass(frozen=True)
class Verdict:
    """What the first screen of a comparison says (see the module docstring)."""

    multi: bool
    best: BestLine | None
    solvers: list[SolverLine] = field(default_factory=list)
    variables: list[ValueLine] = field(default_factory=list)
    objective: ValueLine | None = None
    active: list[str] = field(default_factory=list)
    warnings: list[Flag] = field(default_factory=list)
    reference: str | None = None
    fronts: list[FrontLine] = field(default_factory=list)


def at_bound(variable: Variable, value: float | None, rtol: float = BOUND_RTOL) -> str | None:
    """``"lower"`` or ``"upper"`` when ``value`` lies within ``rtol`` of the range of that bound."""
    if value is None:
        return None
    tol = rtol * (variable.upper - variable.lower)
    return "lower" if value <= variable.lower + tol else "upper" if value >= variable.upper - tol else None


def acceptable_exit(result: Result) -> bool:
    """Whether the run stopped at its solver's acceptable level (status ``acceptable``)."""
    return result.status == "acceptable"


def change_pct(value: float | None, baseline: float | None) -> float | None:
    """``100 (value - baseline) / |baseline|``; None without both or for a zero baseline."""
    if value is None or baseline is None or baseline == 0:
        return None
    return 100.0 * (value - baseline) / abs(baseline)


def verdict(problem: Problem, results: Sequence[Result], best: Result | None, *,
            table: Sequence[Mapping[str, Any]], runs: Sequence[Mapping[str, Any]],
            gradient: Collection[str], baseline: Mapping[str, float],
            reference: str | None = None) -> Verdict:
    """The verdict of a comparison.

    Parameters
    ----------
    problem, results
        The problem and every run (failed ones included).
    best
        The run the page shows as the best solution (None without a feasible run).
    table, runs
        :func:`statistics.comparison_table` and :func:`statistics.run_table` of the results.
    gradient
        Solvers of a gradient algorithm (their runs carry a KKT certificate).
    baseline
        Model outputs at the baseline design ({} without one).
    reference
        The reference ε-constraint solver (several objectives).
    """
    if best is None:
        return Verdict(multi=problem.n_obj > 1, best=None, reference=reference)
    best_line = _best_line(problem, best, gradient)
    warnings = [*_limit_warnings(problem, best)]
    params = {p.name: p.unit for p in problem.family.parameters}
    outputs = {o.name: o.unit for o in problem.family.outputs}
    variables = [_variable_line(v, params.get(v.name, ""), best.x.get(v.name))
                 for v in problem.variables if v.name in best.x]
    bounds = [f"{v.name} at its {v.at_bound} bound ({format_number(v.value)})"
              for v in variables if v.at_bound]
    active = [*(name for name, c in best.constraints.items() if c.get("active")), *bounds]
    if bounds:
        warnings.insert(0, Flag("at-bound", "At a bound: " + "; ".join(bounds)
                                   + ". The optimum may lie beyond the range the spec allows."))
    if problem.n_obj > 1:
        return Verdict(multi=True, best=best_line, variables=[], active=[], warnings=warnings,
                       reference=reference, fronts=_fronts(table, runs))
    o = problem.objectives[0]
    shown, k = display_unit(o.unit or outputs.get(o.name, ""))  # angles in degrees, as on the whole page
    objective = ValueLine(o.name, shown, scaled(best_line.value, k), scaled(baseline.get(o.name), k),
                          change_pct(best_line.value, baseline.get(o.name)))
    if best.design is not None:  # controller designs: no target to race to, no variables tuned
        return Verdict(multi=False, best=best_line, objective=objective, warnings=warnings)
    warnings = [*_run_warnings(problem, results, runs), *warnings]
    return Verdict(multi=False, best=best_line, solvers=_solver_lines(table, runs), variables=variables,
                   objective=objective, active=active, warnings=warnings)


# ------------------------------------------------------------------- helpers
def _variable_line(variable: Variable, unit: str, value: float | None) -> ValueLine:
    """A variable at the optimum as the page shows it: angles in degrees (``formatting.display_unit``)."""
    shown, k = display_unit(variable.unit or unit)
    return ValueLine(variable.name, shown, scaled(value, k), scaled(variable.baseline, k),
                     change_pct(value, variable.baseline), at_bound(variable, value))


def _best_line(problem: Problem, best: Result, gradient: Collection[str]) -> BestLine:
    kkt = best.certificate.get("kkt_residual", best.certificate.get("kkt_residual_max"))
    kkt = float(kkt) if isinstance(kkt, int | float) and np.isfinite(kkt) else None
    if best.design is not None:
        label = "controller design"
    elif best.solver not in gradient:
        label = "metaheuristic only"
    elif acceptable_exit(best):
        label = "acceptable-level exit"
    elif best.status == "optimal" and kkt is not None and kkt <= KKT_TOL:
        label = "KKT-certified"
    else:
        label = "gradient, not certified"
    o = problem.objectives[0]
    return BestLine(best.solver, best.seed, statistics.objective_value(problem, best)
                    if problem.n_obj == 1 else None, o.name if problem.n_obj == 1 else "", label, kkt)


def _solver_lines(table: Sequence[Mapping[str, Any]], runs: Sequence[Mapping[str, Any]]) -> list[SolverLine]:
    times = {t["solver"]: statistics._median([r["wall_time_s"] for r in runs
                                              if r["solver"] == t["solver"] and r["success"]])
             for t in table}
    evals = {t["solver"]: t["median_evaluations_to_target"] for t in table}

    def ratio(values: Mapping[str, float | None], solver: str) -> float | None:
        fastest = min((v for v in values.values() if v), default=None)
        value = values[solver]
        return value / fastest if value is not None and fastest else None

    return [SolverLine(t["solver"], t["n_runs"], t["success_rate"], evals[t["solver"]],
                       ratio(evals, t["solver"]), times[t["solver"]], ratio(times, t["solver"]))
            for t in table]


def _fronts(table: Sequence[Mapping[str, Any]], runs: Sequence[Mapping[str, Any]]) -> list[FrontLine]:
    return [FrontLine(t["solver"], t["n_runs"],
                      statistics._median([r["front_size"] for r in runs
                                          if r["solver"] == t["solver"] and r["feasible"]]),
                      t["hv_gap_median"], t["igd_median"]) for t in table]


def _run_warnings(problem: Problem, results: Sequence[Result],
                  runs: Sequence[Mapping[str, Any]]) -> list[Flag]:
    """Non-unique optimum, acceptable-level exits and "optimal" runs far from the best (one objective)."""
    out = []
    target = statistics.best_known(problem, results)
    winners = [r for r, row in zip(results, runs) if row["success"]]
    spread = []
    for v in problem.variables:
        xs = [r.x[v.name] for r in winners if v.name in r.x]
        if len(xs) > 1 and max(xs) - min(xs) > NON_UNIQUE_SPREAD * (v.upper - v.lower):
            unit, k = display_unit(v.unit)
            spread.append(f"{v.name} from {format_number(scaled(min(xs), k))} to "
                          f"{format_number(scaled(max(xs), k))} {unit}".rstrip())
    if spread:
        out.append(Flag("non-unique", "Non-unique optimum: runs within 10⁻⁴ of the best value lie at "
                           "clearly different points (" + "; ".join(spread) + "): a ridge or several "
                           "optima, so the variables shown are one of many equally good designs."))
    acceptable = [r for r in results if acceptable_exit(r)]
    if acceptable:
        who = ", ".join(sorted({f"{r.solver} seed {r.seed}" for r in acceptable}))
        out.append(Flag("acceptable-exit", f"{len(acceptable)} run{'s' if len(acceptable) != 1 else ''} "
                           f"ended with IPOPT's {IPOPT_ACCEPTABLE} ({who}): converged only to IPOPT's looser "
                           "acceptable tolerances, not certified optimal."))
    far = [(r, row) for r, row in zip(results, runs)
           if r.status == "optimal" and row["feasible"] and target is not None
           and not statistics.within(row["objective"], target, FAR_RTOL)]
    if far:
        who = ", ".join(f"{r.solver} seed {r.seed} ({format_number(row['objective'])})" for r, row in far)
        out.append(Flag("optimal-far", f"Runs reported optimal yet end more than "
                           f"{format_number(100 * FAR_RTOL)} % from the best known value "
                           f"{format_number(target)}: {who}. They stopped at another local optimum."))
    return out


def _limit_warnings(problem: Problem, best: Result) -> list[Flag]:
    """Engineering limits (declared on the family's outputs) the best run crosses on an output the spec
    does not constrain."""
    bounded = {c.name for c in problem.constraints}
    out = []
    for o in problem.family.outputs:
        if o.limit is None or o.name in bounded:
            continue
        value = best.outputs.get(o.name)
        side = o.limit.crossed(value)
        if side is None:
            continue
        shown, k = display_unit(o.unit)
        unit = f" {shown}" if shown else ""
        bound, verb = (o.limit.upper, "exceeds") if side == "above" else (o.limit.lower, "is below")
        crossing = (f"{o.name} = {format_number(scaled(value, k))}{unit} {verb} "
                    f"{format_number(scaled(bound, k))}{unit}")
        out.append(Flag("engineering-limit", f"{crossing}, which the spec does not bound: "
                                             f"{o.limit.why} ({o.limit.source})."))
    return out
