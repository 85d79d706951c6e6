"""The verdict at the top of a comparison, against values worked out by hand from the fabricated runs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from tests.report.conftest import OPTIMAL_VALUE, OPTIMUM, PRESETS, bowl_problem
from workbench.problems.base import (
    STATIC_DEFLECTION_LIMIT,
    Constraint,
    Family,
    Objective,
    Output,
    Parameter,
    Problem,
    Variable,
)
from workbench.report import render_comparison, render_run, statistics
from workbench.report.verdict import Verdict, verdict
from workbench.solvers.base import SolverPreset, make_result
from workbench.spec import load_preset, load_spec

IPOPT = SolverPreset(name="ipopt", algorithm="casadi.ipopt", budget=500, options={})
BASELINE_VALUE = (2.0 - 1) ** 2 + (0.2 - 2) ** 2 + 0.5  # the bowl at its baseline (2, 0.2): 4.74


def judge(problem: Problem, results, gradient=("slsqp", "ipopt")) -> Verdict:
    """The verdict as render_comparison builds it (the best run by its own rule)."""
    from workbench.report.render import _baseline_outputs, _best_run

    runs = statistics.run_table(problem, results)
    table = statistics.comparison_table(problem, results)
    best = _best_run(problem, results, runs, "ipopt")
    return verdict(problem, results, best, table=table, runs=runs, gradient=set(gradient),
                   baseline=_baseline_outputs(problem))


def kinds(v: Verdict) -> list[str]:
    return [w.kind for w in v.warnings]


def bowl_run(problem: Problem, solver: SolverPreset, seed: int, x, evals: int, status="optimal",
             certificate=None):
    value = float(problem.evaluate(np.asarray(x, dtype=float)[None]).F[0, 0])
    return make_result(problem, solver, seed, x=np.asarray(x, dtype=float), status=status,
                       n_evaluations=evals, history=[[evals, value]],
                       certificate=certificate if certificate is not None else {"kkt_residual": 1e-10})


def test_verdict_names_the_certified_best_with_ratios_by_hand(single_problem, single_results):
    v = judge(single_problem, single_results)
    assert (v.best.solver, v.best.seed, v.best.certificate) == ("slsqp", 0, "KKT-certified")
    assert v.best.value == pytest.approx(OPTIMAL_VALUE, rel=1e-12)  # the exact projection, rounding only
    slsqp, ga = v.solvers
    # slsqp: both runs reach 0.625 at evaluation 24, wall times 0.02 and 0.03 s
    assert (slsqp.success_rate, slsqp.evaluations, slsqp.evaluations_ratio) == (1.0, 24.0, 1.0)
    assert slsqp.time_s == pytest.approx(0.025) and slsqp.time_ratio == pytest.approx(1.0)
    # ga: only seed 0 sits on the optimum (seeds 1, 2 are 0.02 and 0.04 off in b, f 1.7 % and 6 %
    # worse), one of four runs; it gets there at its last history entry, in 0.8 s
    (ga0,) = [r for r in single_results if r.solver == "ga" and r.seed == 0]
    assert ga.success_rate == 0.25
    assert ga.evaluations_ratio == pytest.approx(ga0.history[-1][0] / 24)
    assert ga.time_ratio == pytest.approx(0.8 / 0.025)
    # the optimum against the baseline (2, 0.2)
    a, b = v.variables
    assert (a.value, b.value) == pytest.approx(tuple(OPTIMUM))
    assert a.change_pct == pytest.approx(100 * (0.75 - 2.0) / 2.0)
    assert b.change_pct == pytest.approx(100 * (1.75 - 0.2) / 0.2)
    assert v.objective.change_pct == pytest.approx(100 * (OPTIMAL_VALUE - BASELINE_VALUE) / BASELINE_VALUE)
    assert v.active == ["total"] and not v.warnings  # a unique interior optimum on the plane


def test_acceptable_level_exit_is_not_called_certified(single_problem):
    p = single_problem
    acceptable = {"kkt_residual": 2e-9, "ipopt": {"return_status": "Solved_To_Acceptable_Level"}}
    results = [bowl_run(p, IPOPT, 0, OPTIMUM, 30, status="acceptable", certificate=acceptable),
               bowl_run(p, PRESETS["ga"], 0, OPTIMUM + [1e-3, -1e-3], 2000, status="budget")]
    v = judge(p, results)
    assert v.best.solver == "ipopt" and v.best.certificate == "acceptable-level exit"
    assert kinds(v) == ["acceptable-exit"] and "ipopt seed 0" in v.warnings[0].text


def test_an_acceptable_run_wears_the_amber_badge_not_the_green_one(single_problem, presets, tmp_path: Path):
    p = single_problem
    acceptable = {"kkt_residual": 2e-9, "ipopt": {"return_status": "Solved_To_Acceptable_Level"}}
    results = [bowl_run(p, IPOPT, 0, OPTIMUM, 30, status="acceptable", certificate=acceptable)]
    html = render_comparison(p, results, tmp_path / "acceptable", {**presets, "ipopt": IPOPT}).read_text()
    assert '<span class="badge acceptable"' in html and '<span class="badge optimal"' not in html
    assert re.search(r"\.badge\.acceptable \{ background: #[0-9a-f]{6}; \}", html)  # its own colour


def test_metaheuristic_only_and_an_optimal_run_far_from_the_best(single_problem):
    p = single_problem
    # an SLSQP run stuck at the baseline reports "optimal" at f = 4.74, 7.6 x the best 0.625
    results = [bowl_run(p, PRESETS["ga"], 0, OPTIMUM, 2000, status="budget", certificate={}),
               bowl_run(p, PRESETS["slsqp"], 0, [2.0, 0.2], 10)]
    v = judge(p, results)
    assert v.best.solver == "ga" and v.best.certificate == "metaheuristic only"
    assert kinds(v) == ["optimal-far"] and "slsqp seed 0" in v.warnings[0].text


def test_a_value_at_a_bound_is_flagged():
    # b <= 1.5 cuts the bowl: the optimum of (a-1)^2 + (b-2)^2 with a + b <= 2.5 moves to (1, 1.5)
    p = bowl_problem(1)
    p = Problem(p.name, p.family, p.parameters,
                [p.variables[0], Variable("b", 0.0, 1.5, "m", "second coordinate", baseline=0.2)],
                p.objectives, p.constraints, title=p.title, spec_sha256=p.spec_sha256)
    v = judge(p, [bowl_run(p, PRESETS["slsqp"], 0, [1.0, 1.5], 20)])
    assert v.best.value == pytest.approx(0.75)  # 0 + 0.25 + 0.5
    assert [x.at_bound for x in v.variables] == [None, "upper"]
    assert kinds(v) == ["at-bound"] and "b at its upper bound" in v.warnings[0].text
    assert v.active == ["total", "b at its upper bound (1.5)"]


def test_a_non_unique_optimum_is_flagged(single_problem):
    # (0.5, 2) and (1, 1.5) are both 0.5 from (1, 2) on the plane a + b = 2.5: f = 0.75 at both.
    # (On this bowl they are not optima; the verdict only reads that runs tie at different x.)
    p = single_problem
    results = [bowl_run(p, PRESETS["slsqp"], 0, [0.5, 2.0], 20),
               bowl_run(p, PRESETS["slsqp"], 1, [1.0, 1.5], 20)]
    v = judge(p, results)
    assert kinds(v) == ["non-unique"]
    # a spreads 0.5 of a range of 3 (17 %, beyond the 5 % threshold), b likewise
    assert "a from 0.5 to 1 m" in v.warnings[0].text and "b from 1.5 to 2 m" in v.warnings[0].text


class Spring(Family):
    """A body on a spring: static deflection m g / k, a stiffer spring costs more."""

    name = "spring"
    description = "spring under a body"
    parameters = (Parameter("k", 1e4, "N/m", "spring rate"), Parameter("mass", 400.0, "kg", "body mass"))
    outputs = (Output("cost", "1", "k / 1 N/m"),
               Output("static_deflection", "m", "m g / k", limit=STATIC_DEFLECTION_LIMIT))

    def model(self, values):
        return {"cost": values["k"] / 1.0, "static_deflection": values["mass"] * 9.81 / values["k"]}


def spring_problem(bounded: bool) -> Problem:
    constraints = [Constraint("static_deflection", upper=10.0, unit="m")] if bounded else []
    return Problem("spring", Spring(), {"k": 1e4, "mass": 400.0}, [Variable("k", 1e3, 1e5, "N/m")],
                   [Objective("cost", "min")], constraints, spec_sha256="cd" * 32)


def test_an_unbounded_static_deflection_above_half_a_metre_is_flagged():
    p = spring_problem(bounded=False)
    v = judge(p, [bowl_run(p, PRESETS["slsqp"], 0, [1e3], 10)])
    assert "engineering-limit" in kinds(v)
    assert "static_deflection = 3.924 m exceeds 0.5 m" in v.warnings[-1].text  # 400 * 9.81 / 1000
    # the same design under a spec that bounds the deflection itself: the spec's limit judges it
    p = spring_problem(bounded=True)
    assert "engineering-limit" not in kinds(judge(p, [bowl_run(p, PRESETS["slsqp"], 0, [1e3], 10)]))


def test_multi_objective_verdict_lists_front_sizes(multi_problem, multi_results):
    runs = statistics.run_table(multi_problem, multi_results, reference_solver="eps-ipopt")
    table = statistics.comparison_table(multi_problem, multi_results, reference_solver="eps-ipopt")
    v = verdict(multi_problem, multi_results, multi_results[0], table=table, runs=runs,
                gradient={"eps-ipopt"}, baseline={}, reference="eps-ipopt")
    assert v.multi and v.best.solver == "eps-ipopt" and v.best.certificate == "KKT-certified"
    ref, nsga2 = v.fronts
    assert (ref.solver, ref.front_size, nsga2.front_size) == ("eps-ipopt", 21, 25)  # points as built
    assert ref.hv_gap >= 0 and ref.igd == 0  # the sweep's own front: below the curve, on its points


def test_verdict_is_the_first_section_and_names_the_best(single_problem, single_results, presets,
                                                         check_page, tmp_path: Path):
    path = render_comparison(single_problem, single_results, tmp_path / "verdict", presets)
    html = path.read_text()
    assert re.findall(r"<h2>([^<]*)</h2>", html)[0] == "Verdict"
    text = check_page(path)["text"]
    verdict_text = text[text.index("Verdict"):text.index("Problem\n")]
    for expected in ("Best distance: 0.625", "slsqp", "KKT-certified", "-86.8 % from the baseline 4.74",
                     "25 % of 4", "Active: total"):
        assert expected in verdict_text, expected


def test_too_few_runs_read_in_the_page(single_problem, single_results, presets, tmp_path: Path):
    # slsqp has 2 runs and ga 3 feasible: 2 / C(5, 2) = 0.2 at best, so no p-value is shown
    html = render_comparison(single_problem, single_results, tmp_path / "few", presets).read_text()
    assert "too few runs for a test" in html



# ------------------------------------------------------------ angles in degrees
def rows(html: str, name: str) -> list[list[str]]:
    """The cells (tags stripped) of every table row of ``html`` that starts with ``name``."""
    found = re.findall(rf"<tr><td><code>{name}</code>.*?</tr>", html)
    return [[re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row)] for row in found]


def test_a_run_page_shows_the_specs_angles_in_degrees(tmp_path: Path):
    # tractor_overturn_speed: "on a 10° side slope" in its title, slope = "10 deg" in the spec
    problem = load_spec("problems/tractor_overturn_speed.toml").build()
    result = make_result(problem, load_preset("ipopt"), 0, x=[2.0], status="feasible", n_evaluations=1,
                         history=[[1, 2.0]])
    html = render_run(problem, result, tmp_path / "overturn").read_text()
    assert rows(html, "slope") == [["slope", "10", "°", "side slope θ"]]  # 0.1745 rad before
    # the static tip slope tan β = (T/2) / h = 0.8 / 0.9: 41.63° (0.7266 rad), value and baseline
    (tip,) = rows(html, "static_tip_slope")
    expected = f"{np.degrees(np.arctan(0.8 / 0.9)):.2f}"
    assert tip[1:4] == [expected, "°", expected]


def test_a_comparison_shows_an_angle_variable_in_degrees(presets, tmp_path: Path):
    # ch6_problem1: the slope is the variable, 0–20 deg, baseline 10 deg; the best is level ground
    problem = load_spec("problems/ch6_problem1.toml").build()
    runs = [make_result(problem, PRESETS["ga"], 0, x=[0.0], status="feasible", n_evaluations=10,
                        history=[[10, 24.4e3]])]
    html = render_comparison(problem, runs, tmp_path / "ch6", presets).read_text()
    assert ["slope", "0", "20", "°", "10"] in [r[:5] for r in rows(html, "slope")]  # the problem statement
    v = judge(problem, runs, gradient=())
    (slope,) = v.variables
    assert (slope.unit, slope.value, slope.baseline, slope.at_bound) == ("deg", 0.0, pytest.approx(10.0),
                                                                         "lower")


def test_an_angle_objective_reads_in_degrees_in_the_verdict(presets, tmp_path: Path):
    """The verdict's best value and the change from the baseline of an objective declared in rad are in
    degrees like the rest of the page (the yaw designs' peak sideslip read 0.0449 rad beside a criterion
    in degrees); tan β = 0.8 / 0.9 for tractor_overturn's static tip slope: 41.63°."""
    from dataclasses import replace

    problem = load_spec("problems/tractor_overturn_speed.toml").build()
    problem = replace(problem, objectives=[Objective("static_tip_slope", "max")], constraints=[])
    runs = [make_result(problem, PRESETS["ga"], 0, x=[2.5], status="feasible", n_evaluations=10,
                        history=[[10, float(np.arctan(0.8 / 0.9))]])]
    v = judge(problem, runs, gradient=())
    assert v.objective.unit == "deg"
    assert v.objective.value == pytest.approx(np.degrees(np.arctan(0.8 / 0.9)), rel=1e-12)
    html = render_comparison(problem, runs, tmp_path / "tip", presets).read_text()
    section = re.search(r'<section id="verdict">.*?</section>', html, re.S).group(0)
    verdict_text = re.sub(r"<[^>]+>", "", section)
    assert f"{np.degrees(np.arctan(0.8 / 0.9)):.4f}" in verdict_text and "°" in verdict_text
