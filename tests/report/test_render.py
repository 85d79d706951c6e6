"""Report pages: self-contained, shared partials, failures rendered rather than raised."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import pytest

from tests.report.conftest import Bowl
from workbench.figures import Column, Curve, DesignRow, DesignSection, LinePlot
from workbench.report import render_comparison, render_run
from workbench.result import Result


def section(html: str, name: str) -> str:
    return re.search(rf'<section id="{name}">.*?</section>', html, re.S).group(0)


def assert_self_contained(html: str) -> None:
    assert not re.search(r"<script\b[^>]*\bsrc\s*=", html)  # the one inline script, never a fetched one
    assert "<link" not in html and "<img" not in html
    assert not re.search(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//""", html)
    assert not re.search(r"url\(\s*['\"]?(?:https?:)?//", html)


def test_run_and_comparison_share_the_problem_statement(single_problem, single_results, presets,
                                                       tmp_path: Path):
    run = render_run(single_problem, single_results[0], tmp_path / "run", presets["slsqp"])
    cmp = render_comparison(single_problem, single_results, tmp_path / "cmp", presets)
    assert run == tmp_path / "run" / "index.html" and cmp == tmp_path / "cmp" / "index.html"
    run_html, cmp_html = run.read_text(), cmp.read_text()
    for html in (run_html, cmp_html):
        assert_self_contained(html)
    assert section(run_html, "problem") == section(cmp_html, "problem")


def test_run_report_content(single_problem, single_results, presets, tmp_path: Path):
    html = render_run(single_problem, single_results[0], tmp_path, presets["slsqp"]).read_text()
    problem = section(html, "problem")
    assert "<h1>Toy bowl</h1>" in html
    for expected in ("Eq. 0.1 (bowl), 0.2 (plane)", "minimise", "m²", "≤ 2.5",
                     "<code>depth</code>", "height of the bowl&#39;s bottom"):
        assert expected in problem, expected
    solution = section(html, "solution")
    assert '<td class="num">0.625</td>' in solution  # objective
    assert '<td class="num">0.75</td>' in solution and '<td class="num">1.75</td>' in solution
    assert '<span class="flag">active</span>' in solution  # a + b = 2.5 is the limit
    assert '<td class="num">4.74</td>' in solution  # baseline objective (2-1)^2 + (0.2-2)^2 + 0.5
    assert "kkt_residual" in solution and "3×10⁻¹⁰" in solution
    assert '<table class="nested">' in solution and "9.314×10⁻¹²" in solution  # nested entries
    assert "total &lt;= 2.5" in solution
    assert "Best feasible value vs model evaluations</figcaption>" in html
    footer = html[html.index('<footer id="provenance">'):]
    assert single_problem.spec_sha256 in footer and presets["slsqp"].sha256 in footer
    assert re.search(r"Generated \d{4}-\d\d-\d\d \d\d:\d\d:\d\d UTC by workbench \d", footer)
    assert "ftol=1e-10" in footer


def test_failed_run_renders_its_message(single_problem, single_results, tmp_path: Path):
    failed = single_results[-1]
    html = render_run(single_problem, failed, tmp_path).read_text()
    assert "population collapsed at generation 7" in html
    assert '<span class="badge failed">failed</span>' in html
    assert "<svg" not in html  # no point to draw, no history


def test_comparison_with_failures_and_no_runs(single_problem, single_results, presets,
                                              tmp_path: Path):
    failed = [r for r in single_results if r.status == "failed"]
    html = render_comparison(single_problem, failed, tmp_path / "failed", presets).read_text()
    assert "No run found a feasible point" in html and "population collapsed" in html
    html = render_comparison(single_problem, [], tmp_path / "empty", presets).read_text()
    assert "No runs to compare" in html and "No run found a feasible point" in html


def test_comparison_tables(single_problem, single_results, presets, tmp_path: Path):
    html = render_comparison(single_problem, single_results, tmp_path, presets).read_text()
    table = section(html, "comparison")
    assert "<details>" in table and "Every run (6)" in table
    assert '>100 %</td>' in table and '>25 %</td>' in table
    assert "Runs without a feasible result (1)" in table
    assert "relative gap of the best feasible value to the best known value (0.625)" in table
    assert "success threshold" in table  # the 1e-4 line in the convergence plot
    assert "Targets reached by model evaluations, as COCO draws them" in table  # the multi-target ECDF
    assert "fraction of (run, target) pairs reached" in table
    footer = html[html.index('<footer id="provenance">'):]
    assert "0, 1, 2, 3" in footer  # GA seeds
    assert presets["eps-ipopt"].sha256 not in footer  # only solvers that ran


def test_multi_objective_reports(multi_problem, multi_results, presets, tmp_path: Path):
    html = render_comparison(multi_problem, multi_results, tmp_path / "cmp", presets).read_text()
    table = section(html, "comparison")
    assert "HV gap" in table and "eps-ipopt</strong>'s gradient ε-constraint sweep" in table
    assert table.count("<svg") == 2  # convergence and Pareto fronts
    assert "Median feasible-front hypervolume vs model evaluations; band" in table
    assert "Pareto front (21 points)" in section(html, "solution")
    run = render_run(multi_problem, multi_results[1], tmp_path / "run", presets["nsga2"])
    assert "Pareto front (25 points)" in run.read_text()


def test_runs_from_another_spec_are_flagged(single_problem, single_results, tmp_path: Path):
    other: Result = replace(single_results[0], spec_sha256="cd" * 32, seed=9)
    html = render_comparison(single_problem, [*single_results, other], tmp_path).read_text()
    assert "Some runs were made from another spec" in html and "cd" * 32 in html


def test_comparison_shows_the_best_run(single_problem, single_results, tmp_path: Path):
    ga_worst, slsqp_second = single_results[4], single_results[1]  # 0.6466 and 0.625
    html = render_comparison(single_problem, [ga_worst, slsqp_second], tmp_path).read_text()
    assert "<strong>slsqp</strong>, seed 1" in section(html, "solution")


def test_a_certified_optimum_is_shown_over_a_tie_inside_the_tolerance(single_problem, single_results,
                                                                      tmp_path: Path):
    slsqp = single_results[0]  # status optimal, value 0.625, KKT residual 3e-10
    # a metaheuristic run "better" by 1e-9 (the feasibility slack), no certificate
    ga = replace(single_results[2], objectives={"distance": 0.625 - 1e-9}, status="feasible")
    html = render_comparison(single_problem, [ga, slsqp], tmp_path).read_text()
    assert "<strong>slsqp</strong>, seed 0" in section(html, "solution")


class BowlDesigns(Bowl):
    """The toy bowl with a designs section: each solver's first run, its distance and seed."""

    def design_section(self, problem, results):
        first = {r.solver: r for r in reversed(results) if r.ok}
        rows = [DesignRow(s, {"distance": r.objectives["distance"]} | ({"seed": r.seed} if s == "ga" else {}))
                for s, r in first.items()]
        seeds = [r.seed for r in results if r.ok]
        return DesignSection("Each solver's first design.",
                             (Column("distance", "distance", "m^2"), Column("seed", "seed")), tuple(rows),
                             (LinePlot("Seeds drawn.", {"seeds": Curve(seeds, seeds, "markers")},
                                       xlabel="seed", ylabel="seed", xscale="linear", yscale="linear"),))


def test_a_design_section_renders_its_table_and_figures(single_problem, single_results, presets,
                                                        tmp_path: Path):
    problem = replace(single_problem, family=BowlDesigns())
    html = render_comparison(problem, single_results, tmp_path, presets).read_text()
    designs = section(html, "designs")
    assert "Each solver&#39;s first design." in designs
    # transposed: one column per design, one row per metric (then the spec's bounded output, judged)
    assert '<th>Criterion</th><th class="num">slsqp</th><th class="num">ga</th></tr>' in designs
    # slsqp has no seed (—); the GA seed-0 run's distance is (0.75-1)² + (1.75-2)² + 0.5
    assert ('<tr><th>distance <span class="muted">(minimise)</span></th><td>m²</td><td class="criterion">'
            '</td><td class="num best">0.625</td><td class="num">0.625</td></tr>') in designs
    seed_row = ('<tr><th>seed</th><td></td><td class="criterion"></td><td class="num">—</td>'
                '<td class="num">0</td>')
    assert seed_row in designs
    assert '<td class="criterion">≤ 2.5 (spec)</td><td class="num pass">2.5' in designs
    assert designs.count("<svg") == 1 and "Seeds drawn.</figcaption>" in designs
    # numbering continues after the comparison's figures (convergence, ECDF), then the best run's
    assert "Figure 3. Seeds drawn." in designs and "Figure 4. Toy transmissibility" in html
    with pytest.raises(ValueError, match="design 'x' has values for speed, which are not columns"):
        DesignSection("", (Column("distance", "distance"),), (DesignRow("x", {"speed": 1.0}),))
