"""The page of an uncertainty study: what the scatter of the uncertain parameters does to the outputs
at one design, with intervals, how likely each constraint is violated, and whether polynomial chaos
agrees with the sample.

:func:`uncertainty_page` turns a :class:`workbench.sampling.Propagation` into an
:class:`UncertaintyPage`: per output its mean, standard deviation and quantiles with their intervals
(in display units), the empirical distribution with the constraint limits, the convergence of the
estimates, the polynomial chaos check, and the inputs' distributions and correlations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.figures import Curve, Figure, LinePlot, MatrixTable
from workbench.problems.base import Problem
from workbench.report.formatting import display_unit, format_unit
from workbench.sampling import Propagation
from workbench.spec import Spec
from workbench.store import Sampling

_RELATION = {"<=": "≤", ">=": "≥", "==": "="}


@dataclass(frozen=True)
class Shown:
    """An estimate in display units: value and interval."""

    value: float
    lower: float
    upper: float


@dataclass(frozen=True)
class OutputRow:
    """One output's estimates (display units) and its chaos check."""

    output: str
    unit: str
    n: int
    mean: Shown
    sd: Shown
    quantiles: list[tuple[float, Shown]]
    chaos_mean: float | None = None
    chaos_sd: float | None = None
    chaos_loo: float | None = None
    chaos_agrees: bool | None = None
    chaos_note: str | None = None


@dataclass(frozen=True)
class ViolationRow:
    """P(a constraint row violated) with its interval, in %."""

    constraint: str
    relation: str
    limit: float
    unit: str
    percent: Shown
    count: int


@dataclass(frozen=True)
class UncertaintyPage:
    """What :file:`uncertainty.html` shows."""

    sampling: Sampling
    propagation: Propagation
    at: list[tuple[str, float, str]]
    inputs: list[tuple[str, str]]
    rows: list[OutputRow]
    violations: list[ViolationRow]
    outside_percent: Shown
    confidence: float
    chaos_order: int | None
    figures: list[Figure] = field(default_factory=list)


def _shown(estimate: Any, factor: float) -> Shown:
    return Shown(estimate.value * factor, estimate.lower * factor, estimate.upper * factor)


def _agrees(sample: Any, chaos_value: float, loo: float, sd: float) -> bool:
    """PCE's moment agrees with the sample's when it lies in the sample's interval widened by the
    expansion's own error (the leave-one-out error as a share of the variance, times the sd)."""
    slack = np.sqrt(max(loo, 0.0)) * sd
    return bool(sample.lower - slack <= chaos_value <= sample.upper + slack)


def uncertainty_page(spec: Spec, problem: Problem, sampling: Sampling,
                     found: Propagation) -> UncertaintyPage:
    """The page of an uncertainty study of ``spec`` (see the module docstring)."""
    u = spec.uncertainty
    assert u is not None
    units = {o.name: o.unit for o in problem.family.outputs}
    rows, figures = [], []
    for name, o in found.outputs.items():
        shown, factor = display_unit(units[name])
        chaos = {}
        if o.chaos is not None:
            chaos = {"chaos_mean": o.chaos.mean * factor, "chaos_sd": o.chaos.sd * factor,
                     "chaos_loo": float(o.chaos.loo_error),
                     "chaos_agrees": _agrees(o.mean, o.chaos.mean, o.chaos.loo_error, o.sd.value)
                     and _agrees(o.sd, o.chaos.sd, o.chaos.loo_error, o.sd.value)}
        rows.append(OutputRow(name, shown, o.n, _shown(o.mean, factor), _shown(o.sd, factor),
                              [(q, _shown(e, factor)) for q, e in o.quantiles.items()],
                              chaos_note=o.chaos_note, **chaos))
        figures.append(_distribution(spec, name, units[name], o, factor))
        if o.convergence:
            figures += _convergence(name, units[name], o.convergence, factor)
    violations = []
    for v in found.violations:
        shown, factor = display_unit(units[v.constraint])
        violations.append(ViolationRow(v.constraint, _RELATION[v.relation], v.limit * factor, shown,
                                       _shown(v.probability, 100.0), v.count))
    if u.joint.d > 1:
        names = u.joint.names
        figures.append(MatrixTable("Correlation of the uncertain parameters: as stated, of the underlying "
                                   "standard normals (Gaussian copula), above the diagonal; of the physical "
                                   "values it gives (Pearson), below.", names, names,
                                   _correlations(u.joint)))
    at = []
    for v in spec.variables:
        shown, factor = display_unit(v.unit)
        at.append((v.name, u.at[v.name] * factor, shown))
    inputs = [(n, f"{m.describe()} {problem.family.parameter(n).unit}".rstrip() + " (SI)")
              for n, m in zip(u.joint.names, u.joint.marginals)]
    return UncertaintyPage(sampling, found, at, inputs, rows, violations, _shown(found.outside, 100.0),
                           u.confidence, u.chaos_order, figures)


def _correlations(joint: Any) -> tuple[tuple[float, ...], ...]:
    normal = joint.correlation if joint.correlation is not None else np.eye(joint.d)
    pearson = joint.pearson_correlation()
    shown = np.where(np.triu(np.ones((joint.d, joint.d), dtype=bool)), normal, pearson)
    shown = np.where(np.abs(shown) < 1e-12, 0.0, shown)  # round-off of a zero correlation's quadrature
    return tuple(tuple(float(v) for v in row) for row in shown)


def _distribution(spec: Spec, name: str, unit: str, o: Any, factor: float) -> LinePlot:
    shown = format_unit(display_unit(unit)[0]) or "1"
    y = o.sorted_values * factor
    p = (np.arange(1, y.size + 1) - 0.5) / y.size
    keep = np.unique(np.linspace(0, y.size - 1, min(y.size, 400)).round().astype(int))
    curves = {"empirical CDF": Curve(y[keep], p[keep])}
    for c in spec.constraints:
        if c.name != name:
            continue
        for limit in (c.lower, c.upper, c.equal):
            if limit is not None:
                label = f"limit {limit * factor:.4g}" + (f" {shown}" if shown != "1" else "")
                curves[label] = Curve([limit * factor] * 2, [0.0, 1.0], "reference")
    marks = [(q, e.value * factor) for q, e in o.quantiles.items()]
    curves["quantiles"] = Curve([v for _, v in marks], [q for q, _ in marks], "highlight")
    return LinePlot(f"Distribution of {name} at the design: the empirical CDF of the {o.n:,} points inside "
                    "the model's domain, its quantiles marked, a constraint's limit as a dashed line.",
                    curves, xlabel=f"{name} ({shown})", ylabel="cumulative probability (1)", xscale="linear",
                    yscale="linear")


def _convergence(name: str, unit: str, points: list[Any], factor: float) -> list[LinePlot]:
    """The mean, and the standard deviation and quantiles, of the first n points against n, each with its
    interval (dashed, in the estimate's colour)."""
    shown = format_unit(display_unit(unit)[0]) or "1"
    n = np.array([c.n for c in points], dtype=float)
    gap = [np.nan]

    def band(estimates: list[Any]) -> tuple[np.ndarray, Curve]:
        value = np.array([e.value for e in estimates]) * factor
        low = np.array([e.lower for e in estimates]) * factor
        high = np.array([e.upper for e in estimates]) * factor
        return value, Curve(np.r_[n, gap, n], np.r_[low, gap, high], "dashed")

    mean, mean_band = band([c.mean for c in points])
    sd, sd_band = band([c.sd for c in points])
    spread_curves: dict[str, Curve] = {"sd": Curve(n, sd), "sd interval": sd_band}
    colors = {"sd": "C0", "sd interval": "C0"}
    for k, q in enumerate(points[0].quantile_levels):
        value, interval = band([c.quantiles[k] for c in points])
        label = f"{100 * q:g} % quantile"
        spread_curves[label], spread_curves[f"{label} interval"] = Curve(n, value), interval
        colors[label] = colors[f"{label} interval"] = f"C{k + 1}"
    return [
        LinePlot(f"Convergence of the mean of {name} with the number of points, with its interval (t "
                 "interval of the first n points, which treats them as independent).",
                 {"mean": Curve(n, mean), "interval": mean_band}, xlabel="points (1)",
                 ylabel=f"mean {name} ({shown})", xscale="log", yscale="linear",
                 colors={"mean": "C0", "interval": "C0"}),
        LinePlot(f"Convergence of the standard deviation and the quantiles of {name}, each with its "
                 "interval (dashed): kurtosis-corrected for the standard deviation, order statistics for the "
                 "quantiles.", spread_curves, xlabel="points (1)", ylabel=f"{name} ({shown})", xscale="log",
                 yscale="linear", colors=colors)]
