"""The reports' small inline interactivity in headless Chromium: sortable comparison tables, hover
titles on plot points, sideways scrolling of wide tables, and print that opens every section.

The expected values come from the stored results (``statistics.comparison_table``, ``statistics.front``),
not from the page: a sort is checked against Python's sort of the table's values, a point's title against
the front the run stored.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from tests.report.conftest import OPTIMUM
from workbench.report import render_comparison, statistics
from workbench.result import Result
from workbench.solvers.base import SolverPreset, make_result

NARROW = {"width": 800, "height": 900}  # the window in which issue 12 saw the main tables clip
PAPER = {"width": 720, "height": 1000}  # about A4 portrait at 96 px/in inside 1 cm margins

# Extra metaheuristics with distinct final values, wall times and evaluation counts, so each
# numeric column of the solver table has one right order (no ties between solvers).
EXTRA = {name: SolverPreset(name=name, algorithm=f"pymoo.{name}", budget=3000, options={})
         for name in ("de", "pso", "cmaes")}
# (distance from the optimum into the feasible side, wall time, evaluations): CMA-ES stays within the
# success tolerance 10⁻⁴ of the optimum, DE and PSO do not.
_EXTRA_RUNS = {"de": (0.004, 1.7, 900), "pso": (0.03, 0.3, 2900), "cmaes": (1e-5, 2.4, 350)}

# The row, column and value of every table that is wider than its box and inside no box that scrolls
# sideways (overflow-x auto or scroll).
_CLIPPED_TABLES = """() => [...document.querySelectorAll('table')].flatMap(t => {
  for (let a = t.parentElement; a && a !== document.body; a = a.parentElement) {
    if (['auto', 'scroll'].includes(getComputedStyle(a).overflowX)) return [];
  }
  const box = t.parentElement.getBoundingClientRect(), r = t.getBoundingClientRect();
  const pad = parseFloat(getComputedStyle(t.parentElement).paddingRight) || 0;
  return r.right > box.right - pad + 1 || r.width > t.parentElement.clientWidth + 1
    ? [[t.rows[0].innerText.slice(0, 60), Math.round(r.width), t.parentElement.clientWidth]] : [];
})"""


@pytest.fixture
def many_results(single_problem, single_results) -> list[Result]:
    """The bowl's SLSQP and GA runs and three seeds of three more metaheuristics."""
    out = list(single_results)
    for name, (offset, wall, evals) in _EXTRA_RUNS.items():
        for seed in range(3):
            x = OPTIMUM - offset * (1 + seed)  # a + b < 2.5: feasible
            value = float(single_problem.evaluate(x[None]).F[0, 0])
            r = make_result(single_problem, EXTRA[name], seed, x=x, status="budget", n_evaluations=evals,
                            history=[[evals / 10, value + 0.5], [evals - 10 * seed, value]])
            r.wall_time_s = wall * (1 + 0.1 * seed)
            out.append(r)
    return out


def _open(browser, path: Path, viewport: dict[str, int]):
    context = browser.new_context(viewport=viewport)
    page = context.new_page()
    page.goto(Path(path).resolve().as_uri(), wait_until="load")
    return context, page


def _solver_order(page) -> list[str]:
    return page.eval_on_selector("#comparison table",
                                 "t => [...t.tBodies[0].rows].map(r => r.cells[0].innerText)")


# (heading, comparison_table key) of numeric columns, one with solvers never on target (missing values)
SORTED_COLUMNS = [("Median", "median"), ("Wall time (s), median", "median_wall_time_s"),
                  ("Evals to target", "median_evaluations_to_target")]


def test_clicking_a_numeric_header_sorts_the_solver_table_by_value(
        single_problem, many_results, presets, check_page, browser, tmp_path):
    path = render_comparison(single_problem, many_results, tmp_path / "many", presets | EXTRA)
    check_page(path)  # no console error, nothing fetched
    table = statistics.comparison_table(single_problem, many_results)
    context, page = _open(browser, path, NARROW)
    try:
        solver_table = page.locator("#comparison table").first
        for heading, key in SORTED_COLUMNS:
            values = {t["solver"]: t[key] for t in table}
            known = sorted((v, s) for s, v in values.items() if v is not None)
            assert len({v for v, _ in known}) == len(known), values  # one right order: no ties
            missing = [s for s, v in values.items() if v is None]  # never on target: last either way
            ascending = [s for _, s in known] + missing
            descending = [s for _, s in reversed(known)] + missing
            assert _solver_order(page) not in (ascending, descending), heading  # a no-op must fail
            header = solver_table.locator("thead th", has_text=re.compile(f"^{re.escape(heading)}$"))
            header.click()
            assert (_solver_order(page), header.get_attribute("aria-sort")) == (ascending, "ascending")
            header.click()
            assert (_solver_order(page), header.get_attribute("aria-sort")) == (descending, "descending")
            page.reload()  # the next column starts from the page's own order
    finally:
        context.close()


def _number(text: str) -> float:
    """A number as :func:`workbench.report.formatting.format_number` writes it (``1,500``,
    ``2.5×10⁻⁷``)."""
    text = text.replace(",", "").translate(str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-"))
    mantissa, _, exponent = text.partition("×10")
    return float(mantissa) * 10.0 ** int(exponent or 0)


def test_pareto_points_have_titles_with_the_stored_front(multi_problem, multi_results, presets, check_page,
                                                         browser, tmp_path):
    path = render_comparison(multi_problem, multi_results, tmp_path / "front", presets)
    check_page(path)
    context, page = _open(browser, path, NARROW)
    try:
        pareto = page.locator("figure", has_text="Pareto fronts")
        titles = pareto.locator("svg use > title").evaluate_all("ts => ts.map(t => t.textContent)")
    finally:
        context.close()
    by_series: dict[str, list[tuple[float, float]]] = {}
    for title in titles:
        series, x, y = title.split("\n")
        assert x.startswith("distance (m²) = ") and y.startswith("norm (m²) = "), title
        point = (_number(x.rsplit(" = ", 1)[1]), _number(y.rsplit(" = ", 1)[1]))
        by_series.setdefault(series, []).append(point)
    fronts = {r.seed: statistics.front(multi_problem, r) for r in multi_results
              if r.solver == "nsga2" and r.ok}
    stored = {"eps-ipopt (reference)": statistics.front(multi_problem, multi_results[0])[:, :2]}
    # the best NSGA-II run by hypervolume is drawn bold, the other faint, as the caption says
    hvs = statistics.run_hypervolumes(multi_problem, multi_results)
    hvs = {r.seed: hv for r, hv in zip(multi_results, hvs) if r.solver == "nsga2"}
    best = max(fronts, key=lambda seed: hvs[seed])
    stored["nsga2 (best of 2)"] = fronts[best]
    stored["nsga2 (run 2 of 2)" if best == 0 else "nsga2 (run 1 of 2)"] = fronts[1 - best]
    assert set(by_series) == {*stored, "baseline"}
    for series, F in stored.items():
        shown = sorted(by_series[series])
        assert len(shown) == len(F), series
        # titles carry 4 significant digits: a relative rounding error of at most 5×10⁻⁴, so rel 1e-3;
        # the norm objective is exactly 0 at the origin, hence the absolute floor
        for (x, y), (fx, fy) in zip(shown, sorted(map(tuple, F)), strict=True):
            assert math.isclose(x, fx, rel_tol=1e-3, abs_tol=1e-12), (series, x, fx)
            assert math.isclose(y, fy, rel_tol=1e-3, abs_tol=1e-12), (series, y, fy)
    base = multi_problem.evaluate(np.array([[2.0, 0.2]])).F[0]  # the variables' baselines
    (bx, by), = by_series["baseline"]
    assert math.isclose(bx, base[0], rel_tol=1e-3) and math.isclose(by, base[1], rel_tol=1e-3)


def test_wide_tables_scroll_visibly_at_800_px_and_print_whole_with_every_section_open(
        single_problem, many_results, multi_problem, multi_results, presets, browser, tmp_path):
    presets = presets | EXTRA
    pages = [render_comparison(single_problem, many_results, tmp_path / "many", presets),
             render_comparison(multi_problem, multi_results, tmp_path / "front", presets)]
    faded = 0
    for path in pages:
        context, page = _open(browser, path, NARROW)
        try:
            closed = page.eval_on_selector_all("details:not([open])", "ds => ds.length")
            assert closed > 0, path.parent.name  # something for printing to open
            page.evaluate("() => document.querySelectorAll('details').forEach(d => { d.open = true; })")
            assert page.evaluate(_CLIPPED_TABLES) == [], path.parent.name
            # a box that hides columns says so: its right edge fades until scrolled to the end
            hiding = page.eval_on_selector_all(".scroll", """bs => bs
                .filter(b => b.scrollWidth > b.clientWidth + 1)
                .map(b => [b.className, getComputedStyle(b).maskImage])""")
            for name, mask in hiding:
                assert "more-right" in name and "linear-gradient" in mask, (path.parent.name, name, mask)
            faded += len(hiding)

            page.reload()
            page.set_viewport_size(PAPER)
            page.emulate_media(media="print")
            # the media change reaches the page's listeners at its next rendering step: wait for it
            page.wait_for_function("() => [...document.querySelectorAll('details')].every(d => d.open)",
                                   timeout=5000)
            hidden = page.eval_on_selector_all("details > :not(summary)", """cs => cs.filter(c =>
                !(c.getBoundingClientRect().height > 0)).map(c => c.parentElement.innerText.slice(0, 40))""")
            assert hidden == [], (path.parent.name, hidden)
            assert page.evaluate(_CLIPPED_TABLES) == [], path.parent.name
            assert page.eval_on_selector_all(  # nothing scrolls sideways on paper
                ".scroll, .grid > div, details", "bs => bs.filter(b => b.scrollWidth > b.clientWidth + 1)"
                                                 ".map(b => b.className)") == []
            assert set(page.eval_on_selector_all(
                "figure", "fs => fs.map(f => getComputedStyle(f).breakInside)")) == {"avoid"}
            page.emulate_media(media="screen")  # on screen again, what printing opened closes again
            page.wait_for_function(
                f"() => document.querySelectorAll('details:not([open])').length == {closed}", timeout=5000)
        finally:
            context.close()
    assert faded, "no table was wider than 800 px: the fade went unchecked"
