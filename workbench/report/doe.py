"""The page of a design of experiments: what the sampled points say, first.

:func:`doe_page` reads a stored :class:`~workbench.store.Sampling` and its points into a
:class:`DoePage`: the answer (how much of the box is feasible, the best feasible point of each
objective against the baseline, which variables move each response most), the table of main-effect
sizes, and the figures — main effects and interactions (:mod:`workbench.doe`), a scatter matrix of the
responses over the variables, and response surfaces of the first objective over the planes of the
strongest variables, evaluated exactly on the model at the best feasible point
(:func:`workbench.problems.design_space.design_space_contours`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench import doe
from workbench.figures import Curve, Figure, LinePlot, ScatterMatrix
from workbench.problems.base import Problem
from workbench.problems.design_space import design_space_contours
from workbench.report.formatting import display_unit, format_unit
from workbench.store import Sampling

MAX_SURFACES = 3
"""Response surfaces drawn at most: the planes of the variable pairs with the largest main effects."""
MAX_INTERACTIONS = 3
"""Interaction plots drawn at most, for the variable pairs with the largest main effects."""


@dataclass(frozen=True)
class Best:
    """The best feasible point of one objective: its value, the point (SI, and as shown: value and
    unit per variable), and the baseline's value."""

    objective: str
    sense: str
    value: float
    unit: str
    point: dict[str, float]
    shown: dict[str, tuple[float, str]]
    baseline: float | None


@dataclass(frozen=True)
class EffectRow:
    """One response's main-effect sizes (max − min of the stratum means, in its display unit) per
    variable, and the variables ranked by them."""

    response: str
    unit: str
    sizes: dict[str, float]
    ranked: list[str]


@dataclass(frozen=True)
class DoePage:
    """What :file:`doe.html` shows."""

    sampling: Sampling
    n_stored: int
    n_feasible: int
    n_outside: int
    outside_reason: str | None
    failed_chunks: dict[int, str]
    best: list[Best]
    effects: list[EffectRow]
    variables: list[dict[str, Any]]
    figures: list[Figure] = field(default_factory=list)


def _shown(unit: str, values: np.ndarray) -> tuple[np.ndarray, str]:
    shown, factor = display_unit(unit)
    return np.asarray(values, dtype=float) * factor, shown


def _label(name: str, unit: str) -> str:
    """An axis label: the name and its display unit (``"1"`` for none)."""
    return f"{name} ({format_unit(display_unit(unit)[0]) or '1'})"


def doe_page(problem: Problem, sampling: Sampling, points: dict[str, np.ndarray],
             failed: dict[int, str]) -> DoePage:
    """The page of ``sampling``'s stored ``points`` on ``problem`` (see the module docstring)."""
    names = problem.variable_names
    X = np.column_stack([points[f"x.{v}"] for v in names]).reshape(-1, len(names))
    feasible = points["feasible"].astype(bool)
    reasons = [r for r in points["reason"] if r]
    unit = (X - problem.lower) / (problem.upper - problem.lower)
    responses = [*dict.fromkeys([*(o.name for o in problem.objectives),
                                 *(c.name for c in problem.constraints)])]
    units = {o.name: problem.family.output(o.name).unit for o in problem.family.outputs}
    best = _best(problem, X, points, feasible)
    effects = []
    for r in responses:
        y, shown = _shown(units[r], points[f"output.{r}"])
        sizes = {v: e.range for v, e in zip(names, doe.main_effects(unit, y), strict=True)} if X.size else {}
        ranked = sorted(sizes, key=lambda v: -np.nan_to_num(sizes[v], nan=-1.0))
        effects.append(EffectRow(r, shown, sizes, ranked))
    figures: list[Figure] = []
    if X.size:
        figures += [_main_effect_plot(problem, r, units[r], unit, points) for r in responses]
        figures += _interaction_plots(problem, responses[0], units[responses[0]], unit, points,
                                      effects[0].ranked)
        figures.append(_scatter(problem, responses, units, X, points, feasible))
        if best and len(names) >= 2:
            top = [names.index(v) for v in effects[0].ranked]
            pairs = [(min(a, b), max(a, b)) for k, a in enumerate(top) for b in top[k + 1:]]
            figures += design_space_contours(problem, best[0].point, pairs=pairs[:MAX_SURFACES],
                                             marked="best design point")
    variables = [{"name": v.name, "unit": v.unit} for v in problem.variables]
    why = Counter(reasons).most_common(1)
    return DoePage(sampling=sampling, n_stored=int(points["point"].size), n_feasible=int(feasible.sum()),
                   n_outside=len(reasons), outside_reason=why[0][0] if why else None, failed_chunks=failed,
                   best=best, effects=effects, variables=variables, figures=figures)


def _best(problem: Problem, X: np.ndarray, points: dict[str, np.ndarray],
          feasible: np.ndarray) -> list[Best]:
    baseline = problem.baseline()
    base_out = problem.evaluate_point(baseline).outputs if baseline is not None else {}
    out = []
    for o in problem.objectives:
        y = np.where(feasible, points[f"output.{o.name}"] * o.sign, np.inf)
        if not feasible.any() or not np.isfinite(y).any():
            continue
        k = int(np.argmin(y))
        unit = problem.family.output(o.name).unit
        shown, factor = display_unit(unit)
        base = float(base_out[o.name][0]) * factor if o.name in base_out else None
        point = problem.as_dict(X[k])
        as_shown = {}
        for v in problem.variables:
            v_unit, v_factor = display_unit(v.unit)
            as_shown[v.name] = (point[v.name] * v_factor, v_unit)
        out.append(Best(o.name, o.sense, float(points[f"output.{o.name}"][k]) * factor, shown, point,
                        as_shown, base))
    return out


def _main_effect_plot(problem: Problem, response: str, unit: str, u: np.ndarray,
                      points: dict[str, np.ndarray]) -> LinePlot:
    y, shown = _shown(unit, points[f"output.{response}"])
    curves = {v: Curve(e.centre, e.mean) for v, e in zip(problem.variable_names, doe.main_effects(u, y),
                                                          strict=True)}
    return LinePlot(f"Main effects on {response}: its mean over the points whose variable lies in each "
                    "level or stratum of its range (0 = lower bound, 1 = upper bound); a flat line, no "
                    "effect. Points outside the model's domain are left out.", curves,
                    xlabel="position in the variable's range (1)", ylabel=_label(response, unit),
                    xscale="linear", yscale="linear")


def _interaction_plots(problem: Problem, response: str, unit: str, u: np.ndarray,
                       points: dict[str, np.ndarray], ranked: list[str]) -> list[LinePlot]:
    names = problem.variable_names
    y, shown = _shown(unit, points[f"output.{response}"])
    plots = []
    top = [names.index(v) for v in ranked]
    for i, j in [(a, b) for k, a in enumerate(top) for b in top[k + 1:]][:MAX_INTERACTIONS]:
        vi, vj = problem.variables[i], problem.variables[j]
        low, high = doe.interaction(u, y, i, j)
        xi, _ = _shown(vi.unit, vi.lower + low.centre * (vi.upper - vi.lower))
        plots.append(LinePlot(
            f"Interaction of {vi.name} and {vj.name} on {response}: its main effect over {vi.name} with "
            f"{vj.name} in the lower and in the upper half of its range; parallel lines mean no "
            "interaction.",
            {f"{vj.name} low": Curve(xi, low.mean), f"{vj.name} high": Curve(xi, high.mean)},
            xlabel=_label(vi.name, vi.unit), ylabel=_label(response, unit), xscale="linear",
            yscale="linear"))
    return plots


def _scatter(problem: Problem, responses: list[str], units: dict[str, str], X: np.ndarray,
             points: dict[str, np.ndarray], feasible: np.ndarray) -> ScatterMatrix:
    xs = [_shown(v.unit, X[:, k]) for k, v in enumerate(problem.variables)]
    ys = [_shown(units[r], points[f"output.{r}"]) for r in responses]
    return ScatterMatrix(
        "Every response over every variable at the design's points (at most "
        "1,500 drawn, a seeded random subset): feasible points in colour, infeasible ones grey.",
        tuple(_label(v.name, v.unit) for v in problem.variables),
        tuple(_label(r, units[r]) for r in responses),
        np.column_stack([a for a, _ in xs]), np.column_stack([a for a, _ in ys]), feasible)
