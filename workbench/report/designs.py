"""Design pages: a comparison whose every run is a controller design, read as designs.

A design study (every solver a design solver: H∞, μ, LQG, MPC, passive) has no decision variables,
one run per design and nothing to race to a target, so the optimiser page's success rates, p-values,
ECDF and convergence mean nothing there. :func:`design_page` builds what a design page shows instead,
as plain data for ``templates/design.html``:

- a :class:`DesignVerdict`: the best design by the spec's objective and how it is backed (the
  optimiser verdict's :class:`~workbench.report.verdict.BestLine`, objective and warnings), how many
  designs pass every criterion, and which fail what;
- the transposed design table (:class:`MetricRow`): one column per design, one row per metric of the
  family's :class:`~workbench.figures.DesignSection` and per output the spec bounds or optimises,
  each cell judged against the metric's criteria: the family's ``Column.below`` (μ peak < 1) and the
  spec's constraint on that output, judged as :meth:`ControlFamily.judge_design` judges it;
- per design a :class:`DesignRecord`: its run, structured certificate
  (:func:`workbench.report.certificates.entries`) and own history (D–K iterations, γ per step) as a
  table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from workbench.figures import Column, DesignSection
from workbench.problems.base import FEASIBILITY_TOL, Constraint, ControlFamily, Problem
from workbench.report import certificates, verdict
from workbench.report.formatting import display_unit, format_number, scaled
from workbench.result import Result

Judgement = Literal["pass", "fail"]


@dataclass(frozen=True)
class Criterion:
    """What a metric must meet: ``text`` as the table states it (``"< 1"``, ``"≤ 0.05 (spec)"``)
    and how to judge a value (``below``: strictly under it; ``constraint``: the spec's bound)."""

    text: str
    below: float | None = None
    constraint: Constraint | None = None

    def judge(self, problem: Problem, value: float | None) -> Judgement | None:
        """``"pass"`` or ``"fail"`` of ``value`` (None: not measured, no judgement)."""
        if value is None:
            return None
        if self.below is not None:
            return "pass" if value < self.below else "fail"
        alone = replace(problem, constraints=[self.constraint])  # judged as judge_design judges it
        ineq, eq = alone.normalised_rows({self.constraint.name: value})
        ok = all(g <= FEASIBILITY_TOL for _, g in ineq) and all(abs(h) <= FEASIBILITY_TOL for _, h in eq)
        return "pass" if ok else "fail"


@dataclass(frozen=True)
class Cell:
    """One design's value of a metric, its judgement against the metric's criteria and whether it is
    the best design's value of the spec's objective."""

    value: float | int | None
    judgement: Judgement | None = None
    best: bool = False


@dataclass(frozen=True)
class MetricRow:
    """One row of the transposed table: a metric, its unit, its criteria and a cell per design."""

    key: str
    heading: str
    unit: str
    criteria: tuple[Criterion, ...]
    cells: tuple[Cell, ...]
    objective: str | None = None  # "minimise"/"maximise" when the row is the spec's objective

    @property
    def criterion(self) -> str:
        return "; ".join(c.text for c in self.criteria)


@dataclass(frozen=True)
class Failure:
    """A design that misses a criterion: which metrics, each as ``heading value (criterion)``."""

    design: str
    misses: tuple[str, ...]


@dataclass(frozen=True)
class DesignVerdict:
    """The first screen of a design page."""

    best: verdict.BestLine | None
    objective: verdict.ValueLine | None
    n_designs: int
    passing: tuple[str, ...]  # designs measured on every criterion that meet them all
    failures: tuple[Failure, ...]
    unjudged: tuple[str, ...]  # designs that miss none but lack a value for some criterion
    best_passing: tuple[str, float] | None  # the best passing design and its objective, when not the best
    criteria: tuple[str, ...]  # "μ RP peak < 1", ...
    unusable: tuple[tuple[str, int, str, str], ...]  # (solver, seed, status, message): no usable design
    warnings: tuple[verdict.Flag, ...] = ()


@dataclass(frozen=True)
class DesignRecord:
    """One design's run: what made it, its certificate and its own history."""

    solver: str
    seed: int
    status: str
    message: str
    method: str
    n_evaluations: int
    wall_time_s: float
    certificate: list[dict[str, Any]]
    history_of: str | None  # the output the history measures (None: a norm on the design's own weights)
    history: tuple[tuple[float, float], ...] = field(default_factory=tuple)  # (evaluation, value), > 1 step


@dataclass(frozen=True)
class DesignColumn:
    """A column of the transposed table: the design's name and its run's status (None: a design the
    family added to the table without a run of its own)."""

    name: str
    status: str | None


@dataclass(frozen=True)
class DesignTable:
    """The transposed design table: one column per design, one row per metric."""

    designs: tuple[DesignColumn, ...]
    metrics: tuple[MetricRow, ...]


@dataclass(frozen=True)
class DesignPage:
    """Everything ``design.html`` shows besides the problem statement, figures and provenance."""

    verdict: DesignVerdict
    designs: tuple[DesignColumn, ...]  # column order of the table
    metrics: tuple[MetricRow, ...]
    intro: str
    records: tuple[DesignRecord, ...]
    runs: tuple[Result, ...]


def is_design_study(results: Sequence[Result]) -> bool:
    """Whether a comparison gets a design page: it has runs and every run is a controller design."""
    return bool(results) and all(r.design is not None for r in results)


def design_page(problem: Problem, results: Sequence[Result], section: DesignSection | None,
                baseline: Mapping[str, float]) -> DesignPage:
    """The design page of a design study.

    Parameters
    ----------
    problem, results
        The problem and every run (failed ones included), each a controller design.
    section
        The family's design section (None: the table shows the spec's objectives and constraints of
        each solver's best design).
    baseline
        Model outputs at the baseline design ({} without one), for the objective's change.
    """
    usable = ControlFamily.best_designs(problem, results)
    best = _measured(results) | usable
    table = design_table(problem, results, section)
    designs = [d.name for d in table.designs]
    winner = _winner(problem, usable)
    return DesignPage(
        verdict=_verdict(problem, results, usable, designs, table.metrics, winner, baseline),
        designs=table.designs, metrics=table.metrics, intro=section.intro if section else "",
        records=tuple(_record(best[d]) for d in designs if d in best), runs=tuple(results))


def design_table(problem: Problem, results: Sequence[Result], section: DesignSection | None) -> DesignTable:
    """The transposed table of a family's design section (also on a comparison page that mixes tuned
    and synthesised designs): the section's metrics, then each output the spec optimises or bounds,
    every cell judged against its row's criteria."""
    usable = ControlFamily.best_designs(problem, results)
    best = _measured(results) | usable
    columns = list(section.columns) if section else []
    rows = {r.design: dict(r.values) for r in section.rows} if section else {}
    for name in best:
        rows.setdefault(name, {})
    solvers = list(dict.fromkeys(r.solver for r in results))  # designs the family adds come first
    designs = (*(d for d in rows if d not in solvers), *(s for s in solvers if s in rows))
    keys = {c.key for c in columns}
    outputs = {o.name: o for o in problem.family.outputs}
    columns += [Column(n, n, unit or getattr(outputs.get(n), "unit", ""))
                for n, unit in [*((o.name, o.unit) for o in problem.objectives),
                                *((c.name, c.unit) for c in problem.constraints)] if n not in keys]
    winner = _winner(problem, usable)
    return DesignTable(tuple(DesignColumn(d, best[d].status if d in best else None) for d in designs),
                       tuple(_metric(problem, c, designs, rows, best, winner) for c in columns))


def limit_text(lower: float | None, upper: float | None, equal: float | None) -> str:
    """``= a``, ``≤ b``, ``≥ a`` or ``a … b`` with formatted numbers (a spec constraint's limit)."""
    if equal is not None:
        return f"= {format_number(equal)}"
    if lower is not None and upper is not None:
        return f"{format_number(lower)} … {format_number(upper)}"
    if upper is not None:
        return f"≤ {format_number(upper)}"
    if lower is not None:
        return f"≥ {format_number(lower)}"
    return ""


# ------------------------------------------------------------------- helpers
def _measured(results: Sequence[Result]) -> dict[str, Result]:
    """Each solver's first run with outputs, usable or not: a design that violates a spec constraint
    (status infeasible) still stands in the table, failing that row."""
    out: dict[str, Result] = {}
    for r in results:
        if r.outputs:
            out.setdefault(r.solver, r)
    return out


def _winner(problem: Problem, best: Mapping[str, Result]) -> str | None:
    """The design with the best value of the spec's (first) objective."""
    if not problem.n_obj or not best:
        return None
    name = problem.objectives[0].name
    return min(best, key=lambda s: problem.sign[0] * best[s].objectives[name])


def _criteria(problem: Problem, column: Column, k: float = 1.0) -> tuple[Criterion, ...]:
    """The column's criteria, judged in SI, stated in the page's unit (``k`` from SI to it)."""
    out = []
    if column.below is not None:
        out.append(Criterion(f"< {format_number(scaled(column.below, k))}", below=column.below))
    out += [Criterion(f"{limit_text(scaled(c.lower, k), scaled(c.upper, k), scaled(c.equal, k))} (spec)",
                      constraint=c)
            for c in problem.constraints if c.name == column.key]
    return tuple(out)


def _metric(problem: Problem, column: Column, designs: Sequence[str], rows: Mapping[str, Mapping[str, Any]],
            best: Mapping[str, Result], winner: str | None) -> MetricRow:
    """A metric's row: the family's value of each design, else the design run's output."""
    unit, k = display_unit(column.unit)  # angles in degrees, as everywhere on the page
    criteria = _criteria(problem, column, k)
    objective = next((o for o in problem.objectives[:1] if o.name == column.key), None)
    cells = []
    for d in designs:
        value = rows[d].get(column.key)
        if value is None and d in best:
            value = best[d].outputs.get(column.key)
        judged = [c.judge(problem, value) for c in criteria]  # in SI, as the model gave them
        judgement = None if not judged or None in judged else "fail" if "fail" in judged else "pass"
        cells.append(Cell(scaled(value, k), judgement, best=objective is not None and d == winner))
    sense = ("minimise" if objective.sense == "min" else "maximise") if objective else None
    return MetricRow(column.key, column.heading, unit, criteria, tuple(cells), objective=sense)


def _verdict(problem: Problem, results: Sequence[Result], usable: Mapping[str, Result],
             designs: Sequence[str], metrics: Sequence[MetricRow], winner: str | None,
             baseline: Mapping[str, float]) -> DesignVerdict:
    judged = [m for m in metrics if m.criteria]
    failures, passing, unjudged = [], [], []
    for i, d in enumerate(designs):
        marks = [m.cells[i].judgement for m in judged]
        misses = tuple(f"{m.heading} {format_number(m.cells[i].value)} ({m.criterion})"
                       for m in judged if m.cells[i].judgement == "fail")
        if misses:
            failures.append(Failure(d, misses))
        elif None in marks:
            unjudged.append(d)
        elif marks:
            passing.append(d)
    runner = _winner(problem, {d: usable[d] for d in passing if d in usable})
    best_passing = (runner, usable[runner].objectives[problem.objectives[0].name]) \
        if runner is not None and runner != winner else None
    line = objective = None
    warnings: tuple[verdict.Flag, ...] = ()
    if winner is not None:
        summary = verdict.verdict(problem, results, usable[winner], table=[], runs=[], gradient=(),
                                  baseline=baseline)
        line, objective, warnings = summary.best, summary.objective, tuple(summary.warnings)
    unusable = tuple((r.solver, r.seed, r.status, r.message) for r in results if r.solver not in usable)
    criteria = tuple(f"{m.heading} {m.criterion}" for m in judged)
    return DesignVerdict(line, objective, len(designs), tuple(passing), tuple(failures), tuple(unjudged),
                         best_passing, criteria, unusable, warnings)


def _record(r: Result) -> DesignRecord:
    """A design's run; its own history (``Design.own_history``) or, when that measures the spec's
    objective, the run's history: (evaluation, value) pairs, kept when there are steps to compare
    (a one-step history repeats the certificate's norm)."""
    design = r.design
    history = design.own_history or tuple((float(a), float(b)) for a, b in r.history)
    return DesignRecord(r.solver, r.seed, r.status, r.message, design.method, r.n_evaluations, r.wall_time_s,
                        certificates.entries(r), design.history_of, history if len(history) > 1 else ())
