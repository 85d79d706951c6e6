"""rigid_wheel report figures: efficiency and forces over slip against the IPOPT optimum, the
design-space contour against Problem.evaluate and against the constraints evaluated directly."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import REPO
from workbench.figures import ContourPlot, LinePlot
from workbench.models import soils, wheel
from workbench.problems import Constraint, Objective, Problem, Variable
from workbench.problems.design_space import CONTOUR_POINTS
from workbench.problems.rigid_wheel import RigidWheel
from workbench.report import render_run
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

SPEC = REPO / "problems" / "tractive_efficiency_rigid_wheel.toml"


@pytest.fixture(scope="module")
def study():
    problem = load_spec(SPEC).build()
    result = solve(problem, load_preset("ipopt"), 0)
    assert result.status == "optimal"
    return problem, result, problem.family.figures(problem, result.x)


def test_the_figures_are_two_slip_plots_and_one_contour_with_units(study):
    _, _, figures = study
    assert [type(f) for f in figures] == [LinePlot, LinePlot, ContourPlot]
    efficiency, forces, contour = figures
    assert (efficiency.xlabel, efficiency.ylabel) == ("slip s (%)", "tractive efficiency (%)")
    assert forces.ylabel == "force (kN)"
    assert (contour.xlabel, contour.ylabel, contour.zlabel) == ("load (kN)", "slip (%)",
                                                                 "tractive efficiency (%)")
    assert set(efficiency.curves) == {"optimum design", "baseline design", "optimum", "baseline"}
    assert forces.curves["drawbar pull limit 0.6 kN"].style == "reference"
    assert set(contour.points) == {"optimum", "baseline"}
    assert set(contour.boundaries) == {"drawbar pull ≥ 0.6 kN", "sinkage ≤ 4 cm"}


def test_the_marked_optimum_is_the_runs_objective_and_drawbar_pull(study):
    _, result, (efficiency, forces, _) = study
    point = efficiency.curves["optimum"]
    assert point.x[0] == pytest.approx(100 * result.x["slip"], rel=1e-15)
    # the same model on the same point, evaluated in another batch: the sinkage secant stops at
    # |log Fz - log W| < 1e-13, and d ln(efficiency)/d ln W = -0.23 and d ln(pull)/d ln W = O(1) here, so
    # another iterate moves them by ~1e-13 relative: 1e-12 (measured 0, and ≤ 4.4e-14 batch against single
    # over the contour's nodes, also with NumPy's SIMD dispatch off)
    assert point.y[0] == pytest.approx(100 * result.objectives["tractive_efficiency"], rel=1e-12)
    assert forces.curves["optimum"].y[0] == pytest.approx(result.constraints["drawbar_pull"]["value"] / 1e3,
                                                          rel=1e-12)


def test_the_efficiency_curve_peaks_among_feasible_slips_at_the_ipopt_optimum(study):
    """The optimum's load held, a fine slip grid: no feasible slip is better than IPOPT's, and the best
    grid slip is within one step of it, as far below as the curve's slope over one step allows."""
    problem, result, (efficiency, forces, _) = study
    s, eta = efficiency.curves["optimum design"].x, efficiency.curves["optimum design"].y
    pull = forces.curves["drawbar pull, optimum design"].y
    np.testing.assert_array_equal(forces.curves["drawbar pull, optimum design"].x, s)
    feasible = (pull >= 0.6) & np.isfinite(eta)  # sinkage is inactive at this load (below)
    assert result.outputs["sinkage"] < 0.04 * 0.9
    best = 100 * result.objectives["tractive_efficiency"]
    k = int(np.nanargmax(np.where(feasible, eta, np.nan)))
    step = s[1] - s[0]
    slope = abs(eta[k + 1] - eta[k]) / step
    # IPOPT's constraint tolerance (1e-8 relative on DP) lets it sit that far beyond the limit:
    # the efficiency gained there is slope × 1e-8 × (ds/dDP) ≈ 1e-9 %, bounded by 1e-7 %
    assert eta[k] <= best + 1e-7
    assert eta[k] >= best - slope * step  # the grid misses the optimum by at most one step
    assert abs(s[k] - 100 * result.x["slip"]) <= step


def test_the_contour_maximum_over_feasible_nodes_is_bounded_by_the_optimum(study):
    """Brute force over the 60 × 60 plane against IPOPT: no feasible node is better, the best node is
    within one grid cell of the optimum and within the objective's variation over a cell."""
    _, result, (_, _, contour) = study
    z = np.where(contour.feasible, contour.z, np.nan)
    j, i = np.unravel_index(np.nanargmax(z), z.shape)
    best = 100 * result.objectives["tractive_efficiency"]
    assert z[j, i] <= best + 1e-7  # IPOPT's 1e-8 constraint tolerance, as above
    dx, dy = contour.x[1] - contour.x[0], contour.y[1] - contour.y[0]
    assert abs(contour.x[i] - result.x["load"] / 1e3) <= dx
    assert abs(contour.y[j] - 100 * result.x["slip"]) <= dy
    variation = np.nanmax(np.abs(np.diff(contour.z, axis=0))) + np.nanmax(np.abs(np.diff(contour.z, axis=1)))
    assert z[j, i] >= best - variation


@pytest.mark.parametrize("node", ["optimum", (5, 50), (57, 3)])
def test_a_contour_node_is_problem_evaluate_at_that_point(study, node):
    """z[j, i] is the objective at (x[i], y[j]): the optimum's nearest node and two off-diagonal ones
    (a transposed grid fails them)."""
    problem, result, (_, _, contour) = study
    if node == "optimum":
        i = int(np.argmin(np.abs(contour.x - result.x["load"] / 1e3)))
        j = int(np.argmin(np.abs(contour.y - 100 * result.x["slip"])))
    else:
        i, j = node
    ev = problem.evaluate(np.array([[1e3 * contour.x[i], contour.y[j] / 100]]))
    assert ev.domain[0] == 0
    # one point alone against a 3600-point batch: the secant's stopping rule (1e-13 on the log
    # residual) may end a different iterate; the objective then differs by ~1e-13 relative
    assert contour.z[j, i] == pytest.approx(100 * ev.F[0, 0], rel=1e-10)
    assert bool(contour.feasible[j, i]) == bool(ev.feasible[0])


def test_the_feasible_mask_is_the_constraints_evaluated_directly_on_the_wheel_model(study):
    problem, _, (_, _, contour) = study
    load, slip = np.meshgrid(1e3 * contour.x, contour.y / 100)  # (n_y, n_x), as z
    s = soils.SOILS["sandy_loam"]
    r, b = problem.parameters["radius"], problem.parameters["width"]
    soil = wheel.WongReece.bekker(b, s.k_c, s.k_phi, s.n, s.c, s.phi, problem.parameters["shear_modulus"])
    z = wheel.sinkage(load.ravel(), slip.ravel(), r, b, soil)
    pull = wheel.forces(z, slip.ravel(), r, b, soil)["drawbar_pull"]
    pull, z = pull.reshape(load.shape), z.reshape(load.shape)
    direct = (pull >= 600.0) & (z <= 0.04)
    # nodes within 1e-6 of a limit could fall either way of the 1e-8 feasibility tolerance
    clear = (np.abs(pull / 600.0 - 1) > 1e-6) & (np.abs(z / 0.04 - 1) > 1e-6)
    assert clear.sum() > 0.99 * clear.size
    np.testing.assert_array_equal(contour.feasible[clear], direct[clear])
    # each boundary changes sign where its constraint does
    np.testing.assert_array_equal(contour.boundaries["drawbar pull ≥ 0.6 kN"][clear] <= 0, pull[clear] >= 600)
    np.testing.assert_array_equal(contour.boundaries["sinkage ≤ 4 cm"][clear] <= 0, z[clear] <= 0.04)


def _problem(variables: list[Variable]) -> Problem:
    family = RigidWheel()
    names = {v.name for v in variables}
    fixed = {p.name: p.default for p in family.parameters if p.name not in names}
    return Problem("wheel", family, {**fixed, "soil": "sandy_loam"}, variables,
                   [Objective("tractive_efficiency", "max")], [Constraint("drawbar_pull", lower=600.0)])


def test_three_variables_give_every_pair_with_the_third_held_at_the_design():
    problem = _problem([Variable("load", 2e3, 5e3), Variable("slip", 0.05, 0.4), Variable("width", 0.2, 0.5)])
    x = {"load": 3500.0, "slip": 0.3, "width": 0.35}
    figures = problem.family.figures(problem, x)
    contours = [f for f in figures if isinstance(f, ContourPlot)]
    assert [(c.xlabel, c.ylabel) for c in contours] == [("load (kN)", "slip (%)"), ("load (kN)", "width (m)"),
                                                       ("slip (%)", "width (m)")]
    assert "width held at the optimum's" in contours[0].caption
    assert "baseline design" not in figures[0].curves  # no baseline in this problem
    load_width = contours[1]
    i, j = 40, 10
    ev = problem.evaluate(np.array([[1e3 * load_width.x[i], x["slip"], load_width.y[j]]]))
    assert load_width.z[j, i] == pytest.approx(100 * ev.F[0, 0], rel=1e-10)  # batch vs single, as above
    assert load_width.z.shape == (CONTOUR_POINTS, CONTOUR_POINTS)


def test_a_fixed_slip_still_gets_its_slip_curves_and_one_variable_no_contour():
    problem = _problem([Variable("load", 2e3, 5e3)])
    efficiency, forces = problem.family.figures(problem, {"load": 3000.0})
    point = efficiency.curves["optimum"]
    assert point.x[0] == pytest.approx(100 * RigidWheel.parameter("slip").default)
    ev = problem.evaluate(np.array([[3000.0]]))
    assert point.y[0] == pytest.approx(100 * ev.F[0, 0], rel=1e-12)  # the default slip, same model


def test_the_run_page_draws_the_contour_with_its_colour_bar_and_infeasible_region(study, tmp_path):
    problem, result, _ = study
    page = render_run(problem, result, tmp_path, load_preset("ipopt")).read_text()
    assert page.count("tractive efficiency (%)") >= 3  # two axes and the colour bar
    assert "<pattern" in page and "infeasible" in page
