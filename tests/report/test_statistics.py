"""Comparison statistics against values worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from workbench.problems.base import Family, Objective, Output, Parameter, Problem, Variable
from workbench.report import statistics
from workbench.report.statistics import (
    TARGET_RTOLS,
    best_known,
    certification,
    comparison_table,
    ecdf,
    evaluations_to_target,
    gap_history,
    hypervolume,
    multi_target_ecdf,
    rank_sum_p,
    run_hypervolumes,
    run_table,
    smallest_p,
    tolerance_gaps,
    within,
)
from workbench.result import Result


class Unused(Family):
    """Statistics read results only; the model is never evaluated."""

    name = "unused"
    description = "no model"
    parameters = (Parameter("x", 0.0),)
    outputs = (Output("f"), Output("g"))


def problem(*senses: str) -> Problem:
    names = ["f", "g"][:len(senses)]
    return Problem("p", Unused(), {"x": 0.0}, [Variable("x", 0.0, 1.0)],
                   [Objective(n, s) for n, s in zip(names, senses)])


def run(solver: str, seed: int, f: float | None, history=(), wall=1.0, status="optimal") -> Result:
    """A feasible run with objective ``f``, or a failed one when ``f`` is None."""
    if f is None:
        return Result("p", "", solver, "", seed, "failed", wall_time_s=wall, message="boom")
    return Result("p", "", solver, "", seed, status, x={"x": 0.5}, objectives={"f": f},
                  history=[list(h) for h in history], wall_time_s=wall, n_evaluations=100)


def front_run(solver: str, seed: int, points) -> Result:
    """A run whose Pareto front has raw objective values ``points`` (f, g)."""
    pareto = [{"x": {"x": 0.0}, "objectives": {"f": float(a), "g": float(b)}} for a, b in points]
    return Result("p", "", solver, "", seed, "optimal" if points else "failed", pareto=pareto)


# ----------------------------------------------------------- single objective
@pytest.fixture
def results() -> list[Result]:
    return [
        run("A", 0, 1.0, [(10, 3.0), (50, 1.00009), (80, 1.0)], wall=1.0),
        run("A", 1, 1.00005, [(10, 2.0), (100, 1.00005)], wall=2.0),
        run("A", 2, 3.0, [(10, 3.0)], wall=3.0, status="budget"),
        run("A", 3, 5.0, [(10, 5.0)], wall=4.0, status="feasible"),
        run("A", 4, None, wall=10.0),
        run("B", 0, 1.0002, [(5, 1.0002)], wall=0.5),
        # best-so-far, not the last value: 1.0 at 7 evaluations stays the best
        run("B", 1, 1.0, [(7, 1.0), (9, 1.5)], wall=0.7),
    ]


def test_best_known_respects_the_sense(results):
    assert best_known(problem("min"), results) == 1.0
    assert best_known(problem("max"), results) == 5.0
    assert best_known(problem("min"), [run("A", 0, None)]) is None


def test_within_is_relative():
    assert within(1.00009, 1.0) and not within(1.00011, 1.0)
    assert within(-1.00009, -1.0)
    assert within(5e-5, 0.0) and not within(2e-4, 0.0)  # zero target: absolute 1e-4


def test_evaluations_to_target_reads_the_best_so_far(results):
    assert evaluations_to_target(results[0], 1.0, "min") == 50  # 1.00009 is within 1e-4
    assert evaluations_to_target(results[1], 1.0, "min") == 100
    assert evaluations_to_target(results[2], 1.0, "min") is None
    assert evaluations_to_target(results[6], 1.0, "min") == 7


def test_gap_history_is_relative_with_a_floor():
    assert gap_history([[1, 3.0], [5, 2.0], [9, 2.0]], 2.0) == [[1, 0.5], [5, 1e-6], [9, 1e-6]]
    assert gap_history([[1, -3.0]], -2.0) == [[1, 0.5]]
    assert gap_history([[1, 0.25]], 0.0) == [[1, 0.25]]


def test_comparison_table_minimise(results):
    a, b = comparison_table(problem("min"), results)
    assert a["solver"] == "A" and b["solver"] == "B"
    assert (a["n_runs"], a["n_feasible"]) == (5, 4)
    assert a["statuses"] == {"optimal": 2, "feasible": 1, "failed": 1, "budget": 1}
    assert a["seeds"] == [0, 1, 2, 3, 4]
    # feasible values sorted: 1, 1.00005, 3, 5
    assert a["best"] == 1.0 and a["worst"] == 5.0
    assert a["median"] == pytest.approx((1.00005 + 3.0) / 2)
    # linear percentiles: q25 at rank 0.75 -> 1 + 0.75 * 5e-5; q75 at rank 2.25 -> 3 + 0.25 * 2
    assert a["iqr"] == pytest.approx(3.5 - 1.0000375)
    assert a["success_rate"] == pytest.approx(2 / 5)  # 1.0 and 1.00005 of five runs
    assert a["median_evaluations_to_target"] == pytest.approx(75.0)  # median of 50 and 100
    assert a["median_wall_time_s"] == pytest.approx(3.0)  # failed runs' time counts too
    assert b["success_rate"] == pytest.approx(0.5)  # 1.0002 is 2e-4 away
    assert b["median_evaluations_to_target"] == 7
    assert (b["best"], b["worst"]) == (1.0, 1.0002)


def test_comparison_table_maximise(results):
    a, b = comparison_table(problem("max"), results)
    assert (a["best"], a["worst"]) == (5.0, 1.0)
    assert a["success_rate"] == pytest.approx(1 / 5)
    assert a["median_evaluations_to_target"] == 10  # the history's running max is 5 at once
    assert b["success_rate"] == 0.0 and b["median_evaluations_to_target"] is None


def test_all_failed_gives_empty_statistics():
    (row,) = comparison_table(problem("min"), [run("A", 0, None), run("A", 1, None)])
    assert row["n_feasible"] == 0 and row["success_rate"] == 0.0
    assert row["best"] is row["median"] is row["iqr"] is row["worst"] is None
    assert row["median_evaluations_to_target"] is None
    assert comparison_table(problem("min"), []) == []


def test_ecdf_steps_by_hand():
    # four runs, one never on target: 1/4 at 10, 3/4 at 50 (two runs), never 1
    assert ecdf([50.0, None, 10.0, 50.0]) == [(10.0, 0.25), (50.0, 0.75)]
    assert ecdf([None, None]) == []
    assert ecdf([]) == []


def test_comparison_table_ecdf(results):
    a, b = comparison_table(problem("min"), results)
    assert a["ecdf"] == [(50.0, 0.2), (100.0, 0.4)]  # two of five runs reach 1.0 within 1e-4
    assert b["ecdf"] == [(7.0, 0.5)]


def test_multi_target_ecdf_counts_run_target_pairs_by_hand():
    # targets 1, 0.1, 0.01 relative to the best known 1.0; run A: gap 0.5 at 10 (reaches 1), 0.05 at 20
    # (0.1), 0 at 40 (0.01); run B: gap 2 at 5 (none), 0.5 at 30 (1); run C failed (counts, reaches none)
    a = run("s", 0, 1.0, history=[[10, 1.5], [20, 1.05], [40, 1.0]])
    b = run("s", 1, 1.5, history=[[5, 3.0], [30, 1.5]])
    c = run("s", 2, None)
    steps = multi_target_ecdf([a, b, c], 1.0, "min", rtols=(1.0, 0.1, 0.01))
    assert steps == [(10.0, 1 / 9), (20.0, 2 / 9), (30.0, 3 / 9), (40.0, 4 / 9)]
    assert multi_target_ecdf([c], 1.0, "min") == []
    # with the success tolerance as the only target it is the single-target ECDF
    assert multi_target_ecdf([a, b, c], 1.0, "min", rtols=(1e-4,)) == ecdf([40.0, None, None])


def test_multi_target_targets_are_five_per_decade_down_to_the_success_tolerance():
    assert TARGET_RTOLS[0] == 1.0 and TARGET_RTOLS[-1] == pytest.approx(statistics.RTOL, rel=1e-12)
    assert np.allclose(np.diff(np.log10(TARGET_RTOLS)), -0.2)


def test_rank_sum_p_against_textbook_values():
    # completely separated samples of 3 and 3: exact two-sided p = 2 / C(6, 3) = 0.1
    assert rank_sum_p([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]) == pytest.approx(0.1)
    # with ties: U = 2 for x = (1, 1, 2), y = (1, 3, 3); normal approximation with tie
    # correction and continuity correction, worked out here without scipy's test
    n1 = n2 = 3
    ties = [3, 1, 2]  # group sizes of the pooled values 1, 2, 3
    var = n1 * n2 / 12 * ((n1 + n2 + 1) - sum(t ** 3 - t for t in ties) / ((n1 + n2) * (n1 + n2 - 1)))
    z = (abs(2 - n1 * n2 / 2) - 0.5) / np.sqrt(var)
    assert rank_sum_p([1.0, 1.0, 2.0], [1.0, 3.0, 3.0]) == pytest.approx(2 * norm.sf(z))
    assert rank_sum_p([2.0, 2.0], [2.0, 2.0]) == pytest.approx(1.0)  # identical: no evidence
    assert rank_sum_p([], [1.0]) is None


def test_comparison_table_p_value_against_the_best_median(results):
    a, b = comparison_table(problem("min"), results)
    # median relative gaps to f* = 1 (gaps <= 1e-4 count as 0): A (0, 0, 2, 4) -> 1, B (2e-4, 0) -> 1e-4
    assert a["p_reference"] == b["p_reference"] == "B"
    assert b["p_value"] is None and b["p_status"] == "reference"
    # 4 against 2 runs: even complete separation gives p = 2 / C(6, 2) = 0.133 > 0.05, so no test
    assert a["p_value"] is None and a["p_status"] == "too few runs"
    (c,) = comparison_table(problem("max"), [run("C", 0, 1.0)])
    assert c["p_reference"] == "C" and c["p_value"] is None and c["p_status"] == "reference"


def test_smallest_p_of_a_rank_sum_test():
    # exact two-sided p of complete separation: 2 / C(n1 + n2, n1)
    assert smallest_p(3, 3) == pytest.approx(2 / 20)
    assert smallest_p(4, 4) == pytest.approx(2 / 70)
    assert smallest_p(1, 1) == 1.0  # 2 / C(2, 1) = 1


def test_three_runs_per_solver_are_too_few_for_a_test():
    # 3 against 3 completely separated values: the exact p is 0.1 at best, never below 0.05
    runs = [run("A", k, 1.0) for k in range(3)] + [run("B", k, f) for k, f in enumerate((2.0, 3.0, 4.0))]
    a, b = comparison_table(problem("min"), runs)
    assert a["p_status"] == "reference" and b["p_status"] == "too few runs"
    assert b["p_value"] is None


def test_a_difference_inside_the_tolerance_picks_no_reference_and_is_not_tested():
    # DE ends 1e-9 (relative) below IPOPT on every seed: inside the 1e-4 success tolerance. Both
    # succeed always; IPOPT needs 20 evaluations, DE 2000, so IPOPT is the reference and DE is tied.
    ipopt = [run("ipopt", k, 2.0, [(20, 2.0)]) for k in range(5)]
    de = [run("de", k, 2.0 * (1 - 1e-9), [(2000, 2.0 * (1 - 1e-9))], status="budget") for k in range(5)]
    de_row, ipopt_row = comparison_table(problem("min"), [*de, *ipopt])
    assert de_row["p_reference"] == "ipopt" and ipopt_row["p_status"] == "reference"
    assert de_row["p_status"] == "tied" and de_row["p_value"] is None


def test_p_value_on_gaps_with_the_tolerance_as_ties():
    # A's five values lie within 1e-4 of f* = 1: five tied zero gaps. B's gaps are 1, 2, 3, 4, 5.
    # U_B = 0; n1 = n2 = 5, one tie group of 5: var = 25/12 (11 - (5^3 - 5) / (10 * 9)), and
    # scipy's asymptotic p with continuity correction (raw values, without ties, would give
    # the exact 2 / C(10, 5) = 0.00794 instead)
    a_values = (1.0, 1.00005, 1.00002, 1.0, 1.00009)
    runs = [run("A", k, f) for k, f in enumerate(a_values)] + [run("B", k, 1.0 + k + 1) for k in range(5)]
    a, b = comparison_table(problem("min"), runs)
    var = 25 / 12 * (11 - (5 ** 3 - 5) / (10 * 9))
    z = (abs(0 - 12.5) - 0.5) / np.sqrt(var)
    assert a["p_status"] == "reference" and b["p_status"] == "tested"
    assert b["p_value"] == pytest.approx(2 * norm.sf(z), rel=1e-9)  # same formula, rounding only
    assert tolerance_gaps([1.0, 1.00005, 1.5], 1.0, 1.0) == pytest.approx([0.0, 0.0, 0.5])
    assert tolerance_gaps([-3.0, -2.0], -2.0, -1.0) == pytest.approx([0.5, 0.0])  # maximise


def test_comparison_table_location_of_the_final_x():
    runs = [Result("p", "", "A", "", k, "optimal", x={"x": x}, objectives={"f": 1.0})
            for k, x in enumerate([0.1, 0.2, 0.4, 0.8])]
    (a,) = comparison_table(problem("min"), [*runs, run("A", 9, None)])
    # median of 0.1, 0.2, 0.4, 0.8 is 0.3; q25 = 0.175, q75 = 0.5 (linear)
    assert a["x"]["x"]["median"] == pytest.approx(0.3)
    assert a["x"]["x"]["iqr"] == pytest.approx(0.5 - 0.175)
    (f,) = comparison_table(problem("min"), [run("F", 0, None)])
    assert f["x"] == {"x": {"median": None, "iqr": None}}


def _certified(solver: str, seed: int, f: float, kkt: float | None) -> Result:
    r = run(solver, seed, f)
    if kkt is not None:
        r.certificate = {"kkt_residual": kkt}
    return r


def test_certification_kkt_residual_and_metaheuristic_gap():
    # ipopt seed 1 is 1e-9 worse than seed 0 but better certified: it is the one reported
    results = [_certified("ipopt", 0, 2.0, 1e-9), _certified("ipopt", 1, 2.000000002, 1e-11),
               _certified("slsqp", 0, 2.5, 1e-7), _certified("ga", 0, 2.0001, None),
               _certified("ga", 1, 3.0, None), run("ga", 2, None)]
    grad = {"ipopt", "slsqp"}
    c = certification(problem("min"), results, grad)
    assert c["best_known"] == 2.0 and c["certified"]
    assert c["gradient"] == {"solver": "ipopt", "seed": 1, "value": 2.000000002, "kkt_residual": 1e-11}
    assert c["metaheuristic"] == {"solver": "ga", "seed": 0, "value": 2.0001, "kkt_residual": None}
    assert c["gap"] == pytest.approx((2.0001 - 2.000000002) / 2.000000002)
    # maximising: the metaheuristic's 3.0 beats every gradient run; gap negative, not certified
    c = certification(problem("max"), results, grad)
    assert c["best_known"] == 3.0 and not c["certified"]
    assert c["gradient"]["value"] == 2.5 and c["metaheuristic"]["value"] == 3.0
    assert c["gap"] == pytest.approx(-(3.0 - 2.5) / 2.5)
    # a metaheuristic's post-hoc KKT check does not make it a gradient run
    c = certification(problem("min"), [_certified("ga", 0, 4.0, 1e-3)], grad)
    assert c["gradient"] is None and c["gap"] is None and not c["certified"]
    assert c["metaheuristic"]["kkt_residual"] == 1e-3
    assert certification(problem("min"), [run("ga", 0, None)], grad) is None


# --------------------------------------------------------------- hypervolume
def test_hypervolume_of_a_staircase():
    # rectangles up to (4, 4): (4-1)(4-3) + (4-2)(3-2) + (4-3)(2-1) = 3 + 2 + 1
    front = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]])
    assert hypervolume(front, np.array([4.0, 4.0])) == pytest.approx(6.0)
    # a dominated point and one beyond the reference add nothing
    extra = np.vstack([front, [[3.0, 3.0], [5.0, 0.5]]])
    assert hypervolume(extra, np.array([4.0, 4.0])) == pytest.approx(6.0)
    assert hypervolume(np.array([[5.0, 5.0]]), np.array([4.0, 4.0])) == 0.0
    assert hypervolume(np.array([[1.0, 1.0, 1.0]]), np.array([2.0, 3.0, 4.0])) == \
        pytest.approx(6.0)


def test_normalised_hypervolume_and_gap():
    """f minimised, g maximised; raw values are scaled and shifted minimisation points.

    In minimisation space, normalised by ideal (0, 0) and nadir (1, 1), the
    reference front is (0, 1), (0.5, 0.5), (1, 0) and NSGA-II's (0.5, 0.5).
    With the reference point (1.1, 1.1):
    HV(ipopt points) = 0.5 * 0.1 + 0.5 * 0.6 + 0.1 * 1.1 = 0.46, HV = 0.6 * 0.6 = 0.36.
    The exact front is the continuous line through the sweep's points:
    HV_ref = 1.1 * 1.1 - integral_0^1 (1 - f) df = 0.71.
    """
    def raw(points):  # f = 10 m1 + 2, g = 3 - m2
        return [(10 * m1 + 2, 3 - m2) for m1, m2 in points]

    p = problem("min", "max")
    results = [front_run("ipopt", 0, raw([(0, 1), (0.5, 0.5), (1, 0)])),
               front_run("nsga2", 0, raw([(0.5, 0.5)])),
               front_run("nsga2", 1, [])]
    assert run_hypervolumes(p, results) == pytest.approx([0.46, 0.36, None])
    rows = run_table(p, results)
    assert rows[1]["hv_gap"] == pytest.approx((0.71 - 0.36) / 0.71)
    assert rows[0]["hv_gap"] == pytest.approx((0.71 - 0.46) / 0.71) and rows[2]["hv_gap"] is None
    assert [r["front_size"] for r in rows] == [3, 1, 0]
    ipopt, nsga2 = comparison_table(p, results)
    assert nsga2["n_runs"] == 2 and nsga2["n_feasible"] == 1
    assert nsga2["hv_median"] == pytest.approx(0.36)
    assert nsga2["hv_gap_median"] == pytest.approx(0.35 / 0.71)
    assert ipopt["hv_best"] == pytest.approx(0.46)
    # without a reference solver there is no gap
    other = comparison_table(p, results, reference_solver="slsqp")
    assert other[1]["hv_gap_median"] is None


def test_continuous_hypervolume_of_a_sampled_curve_converges_to_the_integral():
    # front f2 = (1 - f1)^2 on [0, 1], reference (1.1, 1.1):
    # HV = 1.1 * 1.1 - integral_0^1 (1 - f)^2 df = 1.21 - 1/3
    exact = 1.21 - 1.0 / 3.0
    from workbench.report.statistics import continuous_hypervolume, hypervolume

    f1 = np.linspace(0.0, 1.0, 21)
    pts = np.column_stack([f1, (1 - f1) ** 2])
    ref = np.array([1.1, 1.1])
    assert continuous_hypervolume(pts, ref) == pytest.approx(exact, rel=1e-9)  # PCHIP is exact-ish here
    dense = np.linspace(0.0, 1.0, 2001)
    dense_pts = np.column_stack([dense, (1 - dense) ** 2])
    assert hypervolume(dense_pts, ref) < exact  # any finite set stays below the curve
    assert continuous_hypervolume(dense_pts, ref) == pytest.approx(exact, rel=1e-6)


def test_an_acceptable_run_is_feasible_counted_under_its_own_status(results):
    # A's seed-1 run (1.00005, within 1e-4 of the best 1.0) stopped at IPOPT's acceptable level
    # instead: still a feasible success at the same 100 evaluations, counted as "acceptable"
    results[1] = run("A", 1, 1.00005, [(10, 2.0), (100, 1.00005)], wall=2.0, status="acceptable")
    a, _ = comparison_table(problem("min"), results)
    assert a["statuses"] == {"optimal": 1, "acceptable": 1, "feasible": 1, "failed": 1, "budget": 1}
    assert a["n_feasible"] == 4 and a["success_rate"] == 2 / 5
    assert a["median_evaluations_to_target"] == pytest.approx((50 + 100) / 2)


def test_certification_names_an_optimal_run_before_a_better_residual_at_the_acceptable_level():
    # tractor_ballast_drawbar measured: IPOPT seed 0 optimal (residual 1.5e-13), seed 2 acceptable
    # (1.4e-13) at the same value; the certificate names seed 0, the run the page shows as best
    results = [_certified("ipopt", 0, 2.0, 1.5e-13), _certified("ipopt", 2, 2.0, 1.4e-13)]
    results[1].status = "acceptable"
    c = certification(problem("min"), results, {"ipopt"})
    assert (c["gradient"]["seed"], c["gradient"]["kkt_residual"]) == (0, 1.5e-13)
    # with both acceptable the smaller residual is named again
    results[0].status = "acceptable"
    assert certification(problem("min"), results, {"ipopt"})["gradient"]["seed"] == 2
