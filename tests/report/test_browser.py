"""Reports open cleanly in headless Chromium and show the numbers they are about."""

from __future__ import annotations

from pathlib import Path

from workbench.report import render_comparison, render_run

BEST = "0.625"  # min (a-1)^2 + (b-2)^2 + 0.5 s.t. a + b <= 2.5, at (0.75, 1.75)


def test_run_report_in_browser(single_problem, single_results, presets, check_page, tmp_path: Path):
    result = single_results[0]
    path = render_run(single_problem, result, tmp_path / "run", presets["slsqp"])
    probe = check_page(path)
    text = probe["text"]
    assert BEST in text
    for expected in ("Toy bowl", "Decision variables", "first coordinate", "Eq. 0.1",
                     "≤ 2.5", "active", "kkt_residual", "3×10⁻¹⁰", "Provenance",
                     single_problem.spec_sha256, presets["slsqp"].sha256):
        assert expected in text, expected
    assert probe["nSvgs"] == 2  # the family figure and the convergence history
    assert probe["screenshot"].stat().st_size > 10_000


def test_comparison_report_in_browser(single_problem, single_results, presets, check_page,
                                      tmp_path: Path):
    path = render_comparison(single_problem, single_results, tmp_path / "comparison", presets)
    probe = check_page(path)
    text = probe["text"]
    assert BEST in text
    for expected in ("Solvers compared", "100 %", "25 %", "population collapsed", "Every run",
                     "p vs best median", "reference", "Best known value and its certificate",
                     "KKT point: residual 3×10⁻¹⁰", "Where the optimum lies", "0.75", "1.75",
                     presets["ga"].sha256, presets["slsqp"].sha256):
        assert expected in text, expected
    assert probe["nSvgs"] == 3  # convergence, runs-on-target ECDF, the best solution's family figure


def test_multi_objective_comparison_in_browser(multi_problem, multi_results, presets, check_page,
                                               tmp_path: Path):
    path = render_comparison(multi_problem, multi_results, tmp_path / "front", presets)
    probe = check_page(path)
    text = probe["text"]
    for expected in ("HV gap", "Pareto front (21 points)", "no feasible individual",
                     "eps-ipopt (reference)"):
        assert expected in text, expected
    assert probe["nSvgs"] == 2  # convergence and Pareto fronts (the ε-constraint run has no single x)


def test_all_failed_comparison_in_browser(single_problem, single_results, presets, check_page,
                                          tmp_path: Path):
    failed = [r for r in single_results if r.status == "failed"]
    path = render_comparison(single_problem, failed, tmp_path / "failed", presets)
    text = check_page(path)["text"]
    assert "No run found a feasible point" in text
    assert "population collapsed at generation 7" in text
