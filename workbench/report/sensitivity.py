"""The page of a global sensitivity study: which inputs move each output, and how sure that is.

:func:`sensitivity_page` turns a stored sensitivity study and its indices
(:func:`workbench.sampling.indices`) into a :class:`SensitivityPage`: per output, its inputs ranked by
total Sobol' index (or Morris μ*) with their intervals, the share of its variance that no single input
explains alone (1 − Σ S_i: interactions), the inputs it does not depend on, and the bar charts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.figures import BarChart, Curve, Figure, LinePlot
from workbench.problems.base import Problem
from workbench.report.formatting import display_unit, format_unit
from workbench.sampling import NotAnalysed
from workbench.sensitivity import MorrisEffects, SobolIndices
from workbench.store import Sampling

NEGLIGIBLE = 0.01
"""A total index whose upper interval end is below this: the output does not depend on the input
(fixing it anywhere in its range changes at most 1 % of the variance)."""


@dataclass(frozen=True)
class InputRow:
    """One input of one output's table: the estimates and their intervals, in rank order."""

    name: str
    values: dict[str, float]
    lower: dict[str, float]
    upper: dict[str, float]


@dataclass(frozen=True)
class OutputSection:
    """One output: its ranked inputs, what they say, or why there are no indices."""

    output: str
    unit: str
    method: str
    rows: list[InputRow] = field(default_factory=list)
    interactions: float | None = None
    negligible: list[str] = field(default_factory=list)
    reason: str | None = None


@dataclass(frozen=True)
class SensitivityPage:
    """What :file:`sensitivity.html` shows."""

    sampling: Sampling
    n_stored: int
    sections: list[OutputSection]
    figures: list[Figure]
    confidence: float
    failed_chunks: dict[int, str]


def _section(problem: Problem, output: str, found: Any) -> tuple[OutputSection, list[Figure]]:
    unit = problem.family.output(output).unit
    shown, factor = display_unit(unit)
    if isinstance(found, NotAnalysed):
        return OutputSection(output, shown, "", reason=found.reason), []
    if isinstance(found, SobolIndices):
        order = found.ranked()
        rows = [InputRow(found.names[i], {"S1": float(found.first[i]), "ST": float(found.total[i])},
                         {"S1": float(found.first_ci[i, 0]), "ST": float(found.total_ci[i, 0])},
                         {"S1": float(found.first_ci[i, 1]), "ST": float(found.total_ci[i, 1])})
                for i in order]
        chart = BarChart(
            f"Sobol' indices of {output}: first order S_i (the share of its variance the input explains "
            f"alone) and total S_Ti (with every interaction), {100 * found.confidence:g} % bootstrap "
            f"intervals; {found.n:,} base points.", tuple(found.names[i] for i in order),
            {"first order S_i": found.first[order], "total S_Ti": found.total[order]},
            {"first order S_i": found.first_ci[order], "total S_Ti": found.total_ci[order]},
            xlabel="share of the variance (1)")
        negligible = [found.names[i] for i in order if found.total_ci[i, 1] < NEGLIGIBLE]
        return OutputSection(output, shown, "sobol", rows, interactions=float(1.0 - found.first.sum()),
                             negligible=negligible), [chart]
    assert isinstance(found, MorrisEffects)
    order = found.ranked()
    mu_star, ci = found.mu_star * factor, found.mu_star_ci * factor
    rows = [InputRow(found.names[i], {"mu_star": float(mu_star[i]), "mu": float(found.mu[i] * factor),
                                      "sigma": float(found.sigma[i] * factor)},
                     {"mu_star": float(ci[i, 0])}, {"mu_star": float(ci[i, 1])}) for i in order]
    label = format_unit(shown) or "1"
    charts: list[Figure] = [
        BarChart(f"Morris μ* of {output}: the mean absolute change over an input's whole range in one "
                 f"step, {100 * found.confidence:g} % bootstrap intervals; {found.trajectories} trajectories "
                 f"on {found.levels} levels.", tuple(found.names[i] for i in order),
                 {"μ*": mu_star[order]}, {"μ*": ci[order]}, xlabel=f"μ* ({label} per range)"),
        LinePlot(f"Morris σ against μ* of {output}: σ near 0, the input acts linearly and alone; σ of μ*'s "
                 "size or more, non-linearly or through interactions.",
                 {name: Curve([mu_star[i]], [found.sigma[i] * factor], "markers")
                  for i, name in enumerate(found.names)},
                 xlabel=f"μ* ({label} per range)", ylabel=f"σ ({label} per range)", xscale="linear",
                 yscale="linear")]
    return OutputSection(output, shown, "morris", rows), charts


def sensitivity_page(problem: Problem, sampling: Sampling, n_stored: int, found: dict[str, Any],
                     confidence: float, failed: dict[int, str]) -> SensitivityPage:
    """The page of a sensitivity study of ``problem`` whose indices are ``found`` (per output)."""
    sections, figures = [], []
    for output, result in found.items():
        section, charts = _section(problem, output, result)
        sections.append(section)
        figures += charts
    return SensitivityPage(sampling, n_stored, sections, figures, confidence, dict(failed))


def interactions_text(value: float | None) -> str:
    """What 1 − Σ S_i says, in words."""
    if value is None or not np.isfinite(value):
        return ""
    if value < 0.05:
        return "nearly additive: the inputs act one by one"
    return f"{100 * value:.0f} % of the variance comes from interactions between inputs"
