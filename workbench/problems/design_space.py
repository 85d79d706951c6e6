"""Planes of a problem's design space as contour figures, for any family: the first objective over two
decision variables with the feasible region (the rigid wheel's report, the response surfaces of a design
of experiments)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from workbench.figures import ContourPlot
from workbench.problems.base import Problem

CONTOUR_POINTS = 60
"""Grid points per decision variable of a design-space contour (60 × 60 model evaluations)."""
SHOWN_UNITS = {"N": (1e-3, "kN"), "N*m": (1e-3, "kN·m"), "rad": (180.0 / np.pi, "°")}
"""SI units a figure shows in other units: unit to (factor, unit)."""
_RELATION = {"<=": "≤", ">=": "≥", "==": "="}


def shown_as(name: str, unit: str, shown: Mapping[str, tuple[float, str]]) -> tuple[float, str]:
    """(factor, unit) a figure shows the quantity ``name`` of SI unit ``unit`` in: ``shown[name]``, else
    :data:`SHOWN_UNITS`, else SI (``"1"`` for none)."""
    return shown.get(name) or SHOWN_UNITS.get(unit) or (1.0, unit or "1")


def _words(name: str) -> str:
    return name.replace("_", " ")


def design_space_contours(problem: Problem, x: Mapping[str, float], *,
                          shown: Mapping[str, tuple[float, str]] | None = None,
                          pairs: Sequence[tuple[int, int]] | None = None,
                          marked: str = "optimum") -> list[ContourPlot]:
    """The first objective over the plane of two decision variables, the others held at ``x``.

    ``shown`` maps a quantity's name to the (factor, unit) it is shown in (:func:`shown_as`);
    ``pairs`` are the planes (indices of variables), ``marked`` names ``x`` in the legend and caption.

    By default every pair when there are at most three variables, else the first two the spec declares.
    Each plane is a :data:`CONTOUR_POINTS` square grid over the two variables' bounds, evaluated in one
    batch by :meth:`Problem.evaluate`: infeasible where a constraint is violated or the model refuses the
    point (``Evaluation.feasible``), each constraint row's ``g = 0`` a boundary, ``x`` and the baseline
    (projected onto the plane) marked.
    """
    if not problem.n_obj or problem.n_var < 2:
        return []
    n_var = problem.n_var
    if pairs is None:
        pairs = [(i, j) for i in range(n_var) for j in range(i + 1, n_var)] if n_var <= 3 else [(0, 1)]

    def _shown(name: str, unit: str) -> tuple[float, str]:
        return shown_as(name, unit, shown or {})

    objective = problem.objectives[0]
    z_factor, z_unit = _shown(objective.name, problem.family.output(objective.name).unit)
    baseline = problem.baseline()
    ineq, eq = problem.constraint_rows()
    centre = np.array([x[name] for name in problem.variable_names], dtype=float)
    shape = (CONTOUR_POINTS, CONTOUR_POINTS)
    plots = []
    for i, j in pairs:
        vi, vj = problem.variables[i], problem.variables[j]
        gx = np.linspace(vi.lower, vi.upper, CONTOUR_POINTS)
        gy = np.linspace(vj.lower, vj.upper, CONTOUR_POINTS)
        X = np.tile(centre, (gx.size * gy.size, 1))
        X[:, i] = np.tile(gx, gy.size)  # row-major: point j * n_x + i is node (row j, column i)
        X[:, j] = np.repeat(gy, gx.size)
        ev = problem.evaluate(X)
        inside = (ev.domain <= 0).reshape(shape)
        g_ineq, g_eq = problem.normalised_rows(ev.outputs)
        boundaries = {}
        for (c, kind, limit, _), (_, g) in zip([*ineq, *eq], [*g_ineq, *g_eq], strict=True):
            factor, unit = _shown(c.name, problem.family.output(c.name).unit)
            label = f"{_words(c.name)} {_RELATION[kind]} {limit * factor:.4g} {unit}"
            boundaries[label] = np.where(inside, g.reshape(shape), np.nan)
        family = problem.family
        (fx, ux), (fy, uy) = (_shown(v.name, family.parameter(v.name).unit) for v in (vi, vj))
        points = {marked: (x[vi.name] * fx, x[vj.name] * fy)}
        if baseline is not None:
            points["baseline"] = (baseline[vi.name] * fx, baseline[vj.name] * fy)
        others = [name for k, name in enumerate(problem.variable_names) if k not in (i, j)]
        held = f", {', '.join(others)} held at the {marked}'s" if others else ""
        z = np.where(inside, ev.outputs[objective.name].reshape(shape), np.nan) * z_factor
        plots.append(ContourPlot(
            f"{_words(objective.name).capitalize()} ({objective.sense}imised) over {_words(vi.name)} and "
            f"{_words(vj.name)}{held}: grey hatched where infeasible (a constraint violated or outside the "
            "model's domain), the constraint boundaries as lines.", gx * fx, gy * fy, z,
            ev.feasible.reshape(shape), xlabel=f"{_words(vi.name)} ({ux})",
            ylabel=f"{_words(vj.name)} ({uy})", zlabel=f"{_words(objective.name)} ({z_unit})",
            boundaries=boundaries, points=points))
    return plots
