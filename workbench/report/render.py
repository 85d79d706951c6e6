"""Render run and comparison reports: one self-contained ``index.html`` each.

The page is built from plain view dicts (this module) and jinja2 templates
(``templates/``): ``run.html`` and ``comparison.html`` extend ``base.html`` and
share the problem statement, solution and provenance macros of
``macros.html``; a comparison whose every run is a controller design is a design
page (``design.html``, its view built by :mod:`workbench.report.designs`).
Certificates are laid out by :mod:`workbench.report.certificates`. Figures are
inline SVG (:mod:`workbench.report.plots`), a family's drawn here from the data
it returns (:mod:`workbench.figures`); the page needs no network, no JavaScript and no file beside it.
"""

from __future__ import annotations

import datetime as dt
import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import jinja2
import numpy as np
from markupsafe import Markup

from workbench import __version__
from workbench.figures import Figure
from workbench.problems.base import Objective, Problem
from workbench.report import certificates, designs, statistics, verdict
from workbench.report import provenance as environments
from workbench.report.formatting import data_value, display_unit, format_number, format_unit, scaled
from workbench.report.plots import convergence_svg, ecdf_svg, figure_markup, pareto_svg
from workbench.result import Result

if TYPE_CHECKING:
    from workbench.fitting import Fitted
    from workbench.sampling import Sampled
    from workbench.solvers.base import SolverPreset
    from workbench.spec import Spec
    from workbench.store import Recipe, Sampling

REFERENCE_ALGORITHM = "ipopt"  # presets of this algorithm ("casadi.ipopt") give the reference front


# ------------------------------------------------------------------ public API
def render_run(problem: Problem, result: Result, out_dir: Path,
               preset: SolverPreset | None = None, recipe: Recipe | None = None) -> Path:
    """Write the report of one run to ``out_dir/index.html``.

    Parameters
    ----------
    problem
        The problem the run solved.
    result
        The run, failed or not.
    out_dir
        Directory to write to (created if missing).
    preset
        The solver preset, shown in the provenance footer when given.
    recipe
        What reproduces the run (command, spec text, data files, versions), shown in the
        reproduction block; None: the block says the report has none.

    Returns
    -------
    pathlib.Path
        The written ``index.html``.
    """
    figures = _family_figures(problem, result)
    if result.history:
        figures.append(_convergence_figure(problem, [result]))
    if problem.n_obj > 1 and result.pareto:
        figures.append(_pareto_figure(problem, [result], reference=None))
    page = _template("run.html").render(
        title=_title(problem), problem=problem_view(problem), run=solution_view(problem, result),
        designs=_design_section(problem, [result]),
        figures=figures,
        provenance=provenance_view(problem, [result], {result.solver: preset} if preset else {}, recipe))
    return _write(out_dir, page)


def render_comparison(problem: Problem, results: Sequence[Result], out_dir: Path,
                      presets: Mapping[str, SolverPreset] | None = None,
                      recipe: Recipe | None = None) -> Path:
    """Write the comparison report of many runs (every solver × seeds) to ``out_dir/index.html``.

    Parameters
    ----------
    problem
        The problem every run solved.
    results
        All runs, failed ones included; an empty list or only failed runs
        still render.
    out_dir
        Directory to write to (created if missing).
    presets
        Solver (preset) name to preset, shown in the provenance footer. The
        first preset whose algorithm is IPOPT (``"casadi.ipopt"``) is the
        gradient ε-constraint sweep whose front is the hypervolume reference;
        without one, the solver named ``"ipopt"`` is.
    recipe
        What reproduces the runs, shown in the reproduction block (see :func:`render_run`).

    Returns
    -------
    pathlib.Path
        The written ``index.html``.

    When every run is a controller design (:func:`designs.is_design_study`), the page is a design
    page (``design.html``, :func:`designs.design_page`) instead of the optimiser comparison.
    """
    presets = dict(presets or {})
    if designs.is_design_study(results):
        return _write(out_dir, _design_page(problem, results, presets, recipe))
    reference = next((name for name, p in presets.items()
                      if p.algorithm.rsplit(".", 1)[-1] == REFERENCE_ALGORITHM),
                     statistics.REFERENCE_SOLVER)
    multi = problem.n_obj > 1
    runs = statistics.run_table(problem, results, reference_solver=reference)
    table = statistics.comparison_table(problem, results, reference_solver=reference)
    best = _best_run(problem, results, runs, reference)
    gradient = _gradient_solvers(results, presets)
    summary = verdict.verdict(problem, results, best, table=table, runs=runs, gradient=gradient,
                              baseline=_baseline_outputs(problem) if best else {}, reference=reference)
    figures = []
    if any(r.history for r in results):
        figures.append(_convergence_figure(problem, results, relative=True))
    if multi and any(r["feasible"] for r in runs):
        figures.append(_pareto_figure(problem, results, reference))
    if not multi and any(r["success"] for r in runs):
        figures.append(_ecdf_figure(results, table))
    page = _template("comparison.html").render(
        title=_title(problem), problem=problem_view(problem), multi=multi, reference=reference,
        designs=_design_section(problem, results),
        table=table, runs=runs, failed=[r for r in runs if not r["feasible"]],
        location=location_view(problem, table, best) if best and not multi else None,
        certification=statistics.certification(problem, results, gradient), verdict=summary,
        best=solution_view(problem, best) if best else None,
        best_figures=_family_figures(problem, best) if best else [], figures=figures,
        provenance=provenance_view(problem, results, presets, recipe))
    return _write(out_dir, page)


def render_doe(problem: Problem, sampling: Sampling, points: Mapping[str, np.ndarray], out_dir: Path,
               failed: Mapping[int, str] | None = None) -> Path:
    """Write the report of a design of experiments (``doe.html``, :func:`workbench.report.doe.doe_page`)
    to ``out_dir/index.html``: ``points`` as :meth:`workbench.store.Store.points` reads them, ``failed``
    the failed chunks' messages."""
    from workbench.report.doe import doe_page

    page = doe_page(problem, sampling, dict(points), dict(failed or {}))
    return _write(out_dir, _template("doe.html").render(
        title=_title(problem), problem=problem_view(problem), page=page, figures=_drawn(page.figures),
        reproduction=reproduction_view(sampling.recipe)))


def render_sampling(spec: Spec, sampled: Sampled, out_dir: Path) -> Path:
    """Write the report of a stored sampling study by its kind: a design of experiments
    (:func:`render_doe`), a sensitivity study (:func:`render_sensitivity`, its indices computed here) or
    an uncertainty study (``uncertainty.html``, :func:`workbench.report.uncertainty.uncertainty_page`)."""
    from workbench.sampling import indices

    problem, record = spec.build(), sampled.sampling
    if record.kind == "uncertainty":
        from workbench.report.uncertainty import uncertainty_page
        from workbench.sampling import propagate

        page = uncertainty_page(spec, problem, record, propagate(spec, sampled))
        return _write(out_dir, _template("uncertainty.html").render(
            title=_title(problem), problem=problem_view(problem), page=page, figures=_drawn(page.figures),
            reproduction=reproduction_view(record.recipe)))
    if record.kind == "sensitivity":
        assert spec.sensitivity is not None
        return render_sensitivity(problem, record, sampled.n_stored, indices(spec, sampled),
                                  spec.sensitivity.confidence, out_dir, sampled.failed)
    return render_doe(problem, record, sampled.points, out_dir, sampled.failed)


def render_fitting(fitted: Fitted, out_dir: Path) -> Path:
    """Write the report of a surrogate study (``surrogate.html``, :func:`workbench.report.fitting.
    fitting_page`) to ``out_dir/index.html``."""
    from workbench.report.fitting import fitting_page

    page = fitting_page(fitted)
    problem = fitted.spec.build()
    return _write(out_dir, _template("surrogate.html").render(
        title=_title(problem), problem=problem_view(problem), page=page, figures=_drawn(page.figures)))


def render_sensitivity(problem: Problem, sampling: Sampling, n_stored: int, found: Mapping[str, Any],
                       confidence: float, out_dir: Path, failed: Mapping[int, str] | None = None) -> Path:
    """Write the report of a global sensitivity study (``sensitivity.html``,
    :func:`workbench.report.sensitivity.sensitivity_page`) to ``out_dir/index.html``: ``found`` the
    indices per output (:func:`workbench.sampling.indices`)."""
    from workbench.report.sensitivity import NEGLIGIBLE, interactions_text, sensitivity_page

    page = sensitivity_page(problem, sampling, n_stored, dict(found), confidence, dict(failed or {}))
    return _write(out_dir, _template("sensitivity.html").render(
        title=_title(problem), problem=problem_view(problem), page=page, figures=_drawn(page.figures),
        negligible=NEGLIGIBLE, interactions_text=interactions_text,
        reproduction=reproduction_view(sampling.recipe)))


# --------------------------------------------------------------------- views
def problem_view(problem: Problem) -> dict[str, Any]:
    """The problem statement: family, variables, objectives, constraints, parameters."""
    fam = problem.family
    outputs = {o.name: o for o in fam.outputs}
    params = {p.name: p for p in fam.parameters}
    variable_names = set(problem.variable_names)
    return {
        "name": problem.name, "title": _title(problem),
        "family": fam.name, "description": fam.description.rstrip("."),
        "equations": fam.equations.rstrip("."),
        "variables": [{"name": v.name, **_shown(v.unit or _unit(params, v.name), lower=v.lower, upper=v.upper,
                                                baseline=v.baseline),
                       "description": v.description or _describe(params, v.name)}
                      for v in problem.variables],
        "objectives": [{"name": o.name, "sense": "minimise" if o.sense == "min" else "maximise",
                        "unit": o.unit or _unit(outputs, o.name),
                        "description": o.description or _describe(outputs, o.name)}
                       for o in problem.objectives],
        "constraints": [{"name": c.name,
                         **_limit(c.unit or _unit(outputs, c.name), c.lower, c.upper, c.equal),
                         "description": c.description or _describe(outputs, c.name)}
                        for c in problem.constraints],
        "parameters": [{"name": name, **_shown(_unit(params, name), value=value),
                        "description": _describe(params, name)}
                       for name, value in problem.parameters.items()
                       if name not in variable_names],
    }


def solution_view(problem: Problem, result: Result) -> dict[str, Any]:
    """One run's solution: x, objectives, constraints, outputs, certificate, Pareto points.

    Where the problem has a baseline design, its objective, constraint and
    output values stand beside the run's.
    """
    fam = problem.family
    outputs = {o.name: o for o in fam.outputs}
    params = {p.name: p for p in fam.parameters}
    base = _baseline_outputs(problem)
    variables = []
    for v in problem.variables:
        value = result.x.get(v.name)
        at = verdict.at_bound(v, value)
        variables.append({"name": v.name, **_shown(v.unit or _unit(params, v.name), value=value,
                                                   lower=v.lower, upper=v.upper, baseline=v.baseline),
                          "at_bound": at})
    objectives = [{"name": o.name, "sense": o.sense,
                   **_shown(o.unit or _unit(outputs, o.name), value=result.objectives.get(o.name),
                            baseline=base.get(o.name))} for o in problem.objectives]
    constraints = [{"name": name, "active": c.get("active"),
                    **_limit(c.get("unit") or _unit(outputs, name), c.get("lower"), c.get("upper"),
                             c.get("equal")),
                    **_shown(c.get("unit") or _unit(outputs, name), value=c.get("value"),
                             baseline=base.get(name))} for name, c in result.constraints.items()]
    names = [*(o.name for o in fam.outputs if o.name in result.outputs),
             *(n for n in result.outputs if n not in outputs)]
    model_outputs = [{"name": n, **_shown(_unit(outputs, n), value=result.outputs[n], baseline=base.get(n)),
                      "description": _describe(outputs, n)}
                     for n in names]
    return {
        "solver": result.solver, "seed": result.seed, "status": result.status,
        "message": result.message, "feasible": result.ok,
        "n_evaluations": result.n_evaluations, "wall_time_s": result.wall_time_s,
        "has_baseline": bool(base), "variables": variables, "objectives": objectives,
        "constraints": constraints, "outputs": model_outputs,
        "certificate": certificates.entries(result),
        "pareto": {"variables": problem.variable_names,
                   "objectives": [o.name for o in problem.objectives],
                   "points": [{"x": [p["x"].get(n) for n in problem.variable_names],
                               "objectives": [p["objectives"].get(o.name)
                                              for o in problem.objectives]}
                              for p in result.pareto]},
    }


def location_view(problem: Problem, table: Sequence[Mapping[str, Any]],
                  best: Result) -> list[dict[str, Any]]:
    """Where the optimum lies: per variable, the best run's value and each solver's final spread.

    ``table`` is :func:`statistics.comparison_table` of one objective; each
    row gets ``name``, ``unit``, ``best`` (the shown best run's value) and
    ``solvers``: one ``{"solver", "median", "iqr"}`` per solver.
    """
    params = {p.name: p for p in problem.family.parameters}
    rows = []
    for v in problem.variables:
        unit, k = display_unit(v.unit or _unit(params, v.name))
        rows.append({"name": v.name, "unit": unit, "best": scaled(best.x.get(v.name), k),
                     "solvers": [{"solver": t["solver"], "median": scaled(t["x"][v.name]["median"], k),
                                  "iqr": scaled(t["x"][v.name]["iqr"], k)} for t in table
                                 if t["x"][v.name].get("median") is not None]})  # designs tune no variables
    return rows


def provenance_view(problem: Problem, results: Sequence[Result],
                    presets: Mapping[str, SolverPreset], recipe: Recipe | None = None) -> dict[str, Any]:
    """What makes the numbers traceable: versions, spec and preset hashes, seeds, date; and under
    ``reproduction`` (:func:`reproduction_view`) what reproduces them."""
    solvers = []
    for name in dict.fromkeys(r.solver for r in results):
        mine = [r for r in results if r.solver == name]
        preset = presets.get(name)
        shas = sorted({r.preset_sha256 for r in mine if r.preset_sha256}
                      or ({preset.sha256} if preset else set()))
        solvers.append({"name": name, "algorithm": preset.algorithm if preset else None,
                        "budget": preset.budget if preset else None,
                        "options": preset.options if preset else {},
                        "preset_sha256": shas, "seeds": sorted(r.seed for r in mine)})
    specs = {r.spec_sha256 for r in results if r.spec_sha256}
    return {
        "generated": dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "renderer_version": __version__,
        "result_versions": sorted({r.workbench_version for r in results if r.workbench_version}),
        "spec_sha256": problem.spec_sha256,
        "foreign_specs": sorted(specs - {problem.spec_sha256}),
        "solvers": solvers,
        "reproduction": reproduction_view(recipe),
    }


def reproduction_view(recipe: Recipe | None) -> dict[str, Any]:
    """The reproduction block: the command and where it ran, the spec and preset TOML texts, the data
    files' sha256 and the library versions of the runs; without a recipe (a store written before one
    was kept, or a page rendered from results alone), what is missing and this renderer's versions."""
    if recipe is None:
        return {"recorded": False, "environment": environments.environment(),
                "missing": "the command, the spec's TOML text and its data files' hashes (the runs were "
                           "stored by a workbench that did not record them, or rendered from results "
                           "alone); the versions are those of this renderer, not of the runs"}
    return {"recorded": True, "missing": None, "command": recipe.command, "cwd": recipe.cwd,
            "spec_path": recipe.spec_path, "spec_toml": recipe.spec_toml,
            "presets": [{"name": tomllib.loads(text).get("name", ""), "sha256": sha, "toml": text}
                        for sha, text in recipe.presets.items()],
            "data_files": [vars(f) for f in recipe.data_files], "environment": recipe.environment}


# ------------------------------------------------------------------- helpers
def _title(problem: Problem) -> str:
    return problem.title or problem.name


def _unit(items: Mapping[str, Any], name: str) -> str:
    return getattr(items.get(name), "unit", "")


def _shown(unit: str, **values: Any) -> dict[str, Any]:
    """``values`` (SI, in ``unit``) as the page shows them, with the shown ``unit``
    (:func:`~workbench.report.formatting.display_unit`: angles in degrees)."""
    shown, k = display_unit(unit)
    return {"unit": shown, **{name: scaled(v, k) for name, v in values.items()}}


def _limit(unit: str, lower: float | None, upper: float | None, equal: float | None) -> dict[str, Any]:
    """A constraint's limit text and unit as the page shows them (angles in degrees)."""
    shown, k = display_unit(unit)
    return {"unit": shown, "limit": designs.limit_text(scaled(lower, k), scaled(upper, k), scaled(equal, k))}


def _describe(items: Mapping[str, Any], name: str) -> str:
    return getattr(items.get(name), "description", "")


def _baseline_outputs(problem: Problem) -> dict[str, float]:
    """Every model output at the baseline design ({} without a baseline)."""
    base = problem.baseline()
    if base is None:
        return {}
    ev = problem.evaluate_point(base)
    if ev.domain[0] > 0:
        return {}
    return {k: float(v[0]) for k, v in ev.outputs.items()}


def _design_page(problem: Problem, results: Sequence[Result], presets: Mapping[str, SolverPreset],
                 recipe: Recipe | None) -> str:
    """The HTML of a design study's page: its verdict, the transposed design table, the family's
    design figures, per design its certificate and own history, and the provenance."""
    section = problem.family.design_section(problem, results)
    page = designs.design_page(problem, results, section, _baseline_outputs(problem))
    return _template("design.html").render(
        title=_title(problem), problem=problem_view(problem), page=page,
        figures=_drawn(section.figures) if section else [],
        section_title=section.title if section else "Designs compared",
        provenance=provenance_view(problem, results, presets, recipe))


def _design_section(problem: Problem, results: Sequence[Result]) -> dict[str, Any] | None:
    """The family's :class:`DesignSection` with its figures drawn (None: the family has none)."""
    section = problem.family.design_section(problem, results)
    if section is None:
        return None
    return {"title": section.title, "intro": section.intro, "columns": section.columns, "rows": section.rows,
            "row_heading": section.row_heading, "transpose": section.transpose,
            "table": designs.design_table(problem, results, section) if section.transpose else None,
            "figures": _drawn(section.figures)}


def _family_figures(problem: Problem, result: Result) -> list[tuple[str, Markup]]:
    """The family's figures at the run's solution, drawn (none for a run without one)."""
    if not result.ok or len(result.x) != problem.n_var:
        return []
    return _drawn(problem.family.figures(problem, result.x))


def _drawn(figures: Sequence[Figure]) -> list[tuple[str, Markup]]:
    """(caption, inline SVG or table) of each figure, as the templates' ``figures`` macro takes them."""
    return [(f.caption, Markup(figure_markup(f))) for f in figures]


def _convergence_figure(problem: Problem, results: Sequence[Result],
                        relative: bool = False) -> tuple[str, Markup]:
    """Best-so-far vs evaluations of runs with a history (median and band per solver).

    With ``relative`` and one objective the curves are relative gaps to the
    best known value, with the success threshold drawn.
    """
    histories: dict[str, list[list[list[float]]]] = {}
    for r in results:
        if r.history:
            histories.setdefault(r.solver, []).append(r.history)
    many = any(len(hs) > 1 for hs in histories.values())
    band = "; band: 25–75 % across seeds" if many else ""
    target = statistics.best_known(problem, results) if relative and problem.n_obj == 1 else None
    if target is None:
        what = "feasible-front hypervolume" if problem.n_obj > 1 else "best feasible value"
        caption = f"{'Median ' + what if many else what.capitalize()} vs model evaluations{band}"
        return caption, Markup(convergence_svg(histories, sense=_history_sense(problem),
                                               ylabel=_history_label(problem)))
    gaps = {s: [statistics.gap_history(h, target) for h in hs] for s, hs in histories.items()}
    floor = format_number(statistics.RTOL / 100)
    caption = (f"{'Median relative' if many else 'Relative'} gap of the best feasible value to "
               f"the best known value ({format_number(target)}) vs model evaluations{band}; "
               f"gaps below {floor} drawn at {floor}")
    return caption, Markup(convergence_svg(gaps, ylabel="relative gap to best known",
                                           target=statistics.RTOL,
                                           target_label="success threshold"))


def _gradient_solvers(results: Sequence[Result], presets: Mapping[str, SolverPreset]) -> set[str]:
    """Solvers of a gradient algorithm (registered with ``kind="gradient"``, whose runs carry a KKT
    certificate): by their preset's algorithm, else by their name read as the algorithm's last part
    (``ipopt`` for ``casadi.ipopt``)."""
    from workbench.solvers import ALGORITHMS

    gradient = {name for name, a in ALGORITHMS.items() if a.kind == "gradient"}
    short = {name.rsplit(".", 1)[-1] for name in gradient}
    return {n for n in {r.solver for r in results}
            if (presets[n].algorithm in gradient if n in presets else n in short)}


def _ecdf_figure(results: Sequence[Result], table: Sequence[Mapping[str, Any]]) -> tuple[str, Markup]:
    """COCO's multi-target runtime ECDF (:func:`statistics.multi_target_ecdf`), one curve per solver."""
    xmax = max((r.n_evaluations for r in results), default=1)
    n = len(statistics.TARGET_RTOLS)
    caption = (f"Targets reached by model evaluations, as COCO draws them: per solver, the fraction of its "
               f"(run, target) pairs whose best feasible value has come within the target of the best known "
               f"value, for {n} targets five per decade from 1 to 10⁻⁴ relative (the last is the success "
               "tolerance; empirical cumulative distribution of evaluations to each target; failed runs "
               "reach none)")
    svg = ecdf_svg({t["solver"]: t["ecdf_targets"] for t in table},
                   n_runs={t["solver"]: t["n_runs"] for t in table}, xmax=xmax,
                   ylabel="fraction of (run, target) pairs reached")
    return caption, Markup(svg)


def _history_sense(problem: Problem) -> str:
    """Which way the recorded history improves: hypervolume grows for several objectives."""
    if problem.n_obj > 1 or not problem.objectives:
        return "max"
    return problem.objectives[0].sense


def _history_label(problem: Problem) -> str:
    if problem.n_obj > 1:
        return "feasible-front hypervolume, as recorded (1)"
    return _objective_label(problem, problem.objectives[0])


def _objective_label(problem: Problem, objective: Objective) -> str:
    """An objective's axis label with its unit, ``(1)`` for a dimensionless one."""
    unit = format_unit(objective.unit or _unit({x.name: x for x in problem.family.outputs}, objective.name))
    return f"{objective.name} ({unit or 1})"


def _pareto_figure(problem: Problem, results: Sequence[Result], reference: str | None) -> tuple[str, Markup]:
    """Each solver's fronts (the best run by hypervolume bold) and the baseline design's objectives; with
    three or more objectives the pairwise projections of the first three."""
    fronts: dict[str, list[np.ndarray]] = {}
    hvs: dict[str, list[float]] = {}
    for r, hv in zip(results, statistics.run_hypervolumes(problem, results)):
        if hv is not None:
            fronts.setdefault(r.solver, []).append(statistics.front(problem, r))
            hvs.setdefault(r.solver, []).append(hv)
    best = {s: int(np.argmax(v)) for s, v in hvs.items()}
    labels = [_objective_label(problem, o) for o in problem.objectives[:3]]
    base = _baseline_outputs(problem)
    baseline = [base[o.name] for o in problem.objectives] if base else None
    caption = ("Pareto fronts: each run's front (faint), each solver's best run by "
               "hypervolume (bold)" + (f", the {reference} ε-constraint front ("
                                       + ("open markers)" if problem.n_obj > 2 else "dashed)")
                                       if reference in fronts else "")
               + (", the baseline design (star)" if baseline else ""))
    if problem.n_obj > 2:
        caption += (f"; the three pairwise projections of the first three of {problem.n_obj} objectives"
                    if problem.n_obj > 3 else "; the three pairwise projections of the three objectives")
    return caption, Markup(pareto_svg(fronts, xlabel=labels[0], ylabel=labels[1],
                                      zlabel=labels[2] if len(labels) > 2 else None, best=best,
                                      reference=reference, baseline=baseline))


def _best_run(problem: Problem, results: Sequence[Result], runs: Sequence[dict[str, Any]],
              reference: str) -> Result | None:
    """The run whose solution the comparison shows.

    Single objective: among the successful runs (within the success tolerance
    of the best known value), a certified one (status ``optimal``, smallest KKT
    residual) if any, else the run with the best feasible objective — so a
    metaheuristic that ties the optimum inside the feasibility tolerance does
    not hide the proven point. Several: the reference solver's
    best-hypervolume run, else the best-hypervolume run.
    """
    feasible = [i for i, row in enumerate(runs) if row["feasible"]]
    if not feasible:
        return None
    if problem.n_obj > 1:
        best = max(feasible, key=lambda i: (results[i].solver == reference, runs[i]["hypervolume"]))
    else:
        sign = problem.objectives[0].sign
        best = max(feasible, key=lambda i: -sign * runs[i]["objective"])
        certified = [i for i in feasible if runs[i]["success"] and results[i].status == "optimal"]
        if certified:
            best = min(certified, key=lambda i: results[i].certificate.get("kkt_residual", math.inf))
    return results[best]


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("workbench.report", "templates"),
        autoescape=jinja2.select_autoescape(["html"]),
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["num"] = format_number
    env.filters["unit"] = format_unit
    env.filters["data_value"] = data_value
    return env


_ENV = _environment()


def _template(name: str) -> jinja2.Template:
    return _ENV.get_template(name)


def _write(out_dir: Path, page: str) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "index.html"
    path.write_text(page, encoding="utf-8")
    return path
