"""IPOPT and SLSQP against closed-form optima, each other, and the analytic Pareto front."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from tests.solvers.conftest import Quadratic
from workbench.problems.base import Constraint, Family, Objective, Output, Parameter, Problem, Variable
from workbench.solvers import SolverPreset, nlp, solve
from workbench.solvers.certificate import KKT_TOL
from workbench.solvers.nlp import LEX_TOL, start_points

IPOPT = SolverPreset("ipopt", "casadi.ipopt", budget=2000, options={"starts": 4})
SLSQP = SolverPreset("slsqp", "scipy.slsqp", budget=2000, options={"starts": 4})


def xy(result) -> np.ndarray:
    return np.array([result.x["x"], result.x["y"]])


@pytest.mark.parametrize(("name", "x_star", "f_star"), [
    ("circle", (0.5, 0.5), 0.5),
    ("on_circle", (-1.0, -1.0), -2.0),
    ("maximise_on_disk", (2**-0.5, 2**-0.5), 2**0.5),
    ("rosenbrock", (1.0, 1.0), 0.0),
    ("rosenbrock_bound", (0.5, 0.25), 0.25),
])
def test_ipopt_reaches_closed_form_optimum(request, name, x_star, f_star):
    problem = request.getfixturevalue(name)
    r = solve(problem, IPOPT, seed=0)
    assert r.status == "optimal"
    # IPOPT stops on the scaled KKT error <= tol = 1e-10, a gradient test: |δx| <= tol / λ_min of
    # the reduced Hessian (0.4 for Rosenbrock at (1, 1)) ≈ 2.5e-10; measured <= 3e-11
    np.testing.assert_allclose(xy(r), x_star, rtol=0, atol=1e-8)
    assert next(iter(r.objectives.values())) == pytest.approx(f_star, abs=1e-8)
    assert r.certificate["kkt_residual"] < 1e-8
    ipopt = r.certificate["ipopt"]
    assert ipopt["return_status"] == "Solve_Succeeded"
    assert ipopt["primal_infeasibility"] < 1e-9
    assert ipopt["dual_infeasibility"] < 1e-9
    assert ipopt["complementarity"] < 1e-8


def test_ipopt_multipliers_match_the_analytic_ones(circle, on_circle, rosenbrock_bound):
    # ∇(x² + y²) = (1, 1) at (0.5, 0.5) against ∇g = -(1, 1) for g = -(x + y - 1): λ = 1
    assert solve(circle, IPOPT, 0).certificate["multipliers"] == {
        "s >= 1": pytest.approx(1.0, abs=1e-7)}
    # ∇(x + y) = (1, 1) against ∇h = (x, y) = (-1, -1) for h = (x² + y² - 2) / 2: μ = 1
    assert solve(on_circle, IPOPT, 0).certificate["multipliers"] == {
        "r2 == 2": pytest.approx(1.0, abs=1e-7)}
    # ∂f/∂x = -1 at (0.5, 0.25); per box unit (width 2.5) the bound multiplier is 2.5
    cert = solve(rosenbrock_bound, IPOPT, 0).certificate
    assert cert["active"] == ["x <= 0.5"]
    assert cert["multipliers"]["x <= 0.5"] == pytest.approx(2.5, abs=1e-6)


@pytest.mark.parametrize("name", ["circle", "on_circle", "maximise_on_disk", "rosenbrock",
                                  "rosenbrock_bound", "rosenbrock_disk"])
def test_slsqp_matches_ipopt(request, name):
    problem = request.getfixturevalue(name)
    a, b = solve(problem, IPOPT, 0), solve(problem, SLSQP, 0)
    assert b.status == "optimal"
    # SLSQP stops on |Δf| < ftol = 1e-10, which pins x only to sqrt(2 ftol / λ_min) ≈ 2e-5 (λ_min
    # of the reduced Hessian >= 0.4 here) but f to ~ftol. Measured: x 3.7e-7 (on_circle, 7e-10
    # with OPENBLAS_CORETYPE=Haswell: SLSQP's subproblems go through LAPACK), f 6e-10.
    np.testing.assert_allclose(xy(b), xy(a), atol=2e-5)
    assert b.objectives == pytest.approx(a.objectives, abs=1e-8)


def test_rosenbrock_in_the_disk_matches_the_published_optimum(rosenbrock_disk):
    # MATLAB's fmincon example: x = (0.7864, 0.6177), f = 0.0457, on the circle.
    r = solve(rosenbrock_disk, IPOPT, 0)
    np.testing.assert_allclose(xy(r), [0.7864, 0.6177], atol=1e-4)
    assert r.objectives["f"] == pytest.approx(0.04567, abs=1e-5)
    assert r.certificate["active"] == ["r2 <= 1"]


def test_slsqp_finite_differences_match_exact_gradients(circle, numpy_only):
    exact = solve(circle, SLSQP, 0)
    fd = solve(circle, SolverPreset("fd", "scipy.slsqp", budget=2000, options={
        "starts": 4, "derivatives": "finite-differences"}), 0)
    np.testing.assert_allclose(xy(fd), xy(exact), atol=1e-6)
    assert fd.n_evaluations > exact.n_evaluations  # each gradient costs n_var points
    fallback = solve(numpy_only, SLSQP, 0)  # no CasADi form: finite differences, said so
    np.testing.assert_allclose(xy(fallback), [0.5, 0.5], atol=1e-6)
    assert "finite differences" in fallback.message
    assert fallback.certificate["kkt_residual"] is None


def test_ipopt_without_a_casadi_form_fails_with_the_reason(numpy_only):
    r = solve(numpy_only, IPOPT, 0)
    assert r.status == "failed"
    assert "no CasADi form" in r.message and "NumPy only" in r.message


@pytest.mark.parametrize("preset", [IPOPT, SLSQP], ids=["ipopt", "slsqp"])
@pytest.mark.parametrize("budget", [1, 7, 30, 60])
def test_gradient_solvers_keep_the_budget(rosenbrock, preset, budget):
    r = solve(rosenbrock, preset.with_budget(budget), 0)
    assert r.n_evaluations <= budget
    assert r.history[-1][0] == r.n_evaluations
    if r.status != "optimal":
        assert r.status == "budget" and r.n_evaluations == budget


def test_start_points_are_a_latin_hypercube():
    U = start_points(3, 8, "lhs", seed=5)
    assert U.shape == (8, 3) and ((U >= 0) & (U < 1)).all()
    for column in U.T:  # one point in each of the 8 strata per variable
        assert sorted(np.floor(column * 8).astype(int)) == list(range(8))
    np.testing.assert_array_equal(U, start_points(3, 8, "lhs", seed=5))
    assert not np.array_equal(U, start_points(3, 8, "lhs", seed=6))


def test_ipopt_epsilon_sweep_is_the_analytic_front(biobjective, hypervolume_2d, analytic_hv):
    r = solve(biobjective, SolverPreset("ipopt", "casadi.ipopt", budget=5000,
                                                options={"starts": 4}), 0)
    assert r.status == "optimal"
    assert len(r.pareto) == 21  # two anchors and 19 interior ε values
    X = np.array([[p["x"]["x"], p["x"]["y"]] for p in r.pareto])
    F = np.array([[p["objectives"]["f1"], p["objectives"]["f2"]] for p in r.pareto])
    np.testing.assert_allclose(X[:, 1], 0.0, atol=1e-8)  # Pareto set: y = 0, 0 <= x <= 2
    np.testing.assert_allclose(F[:, 1], (2 - np.sqrt(F[:, 0])) ** 2, atol=1e-8)
    # ε runs evenly from f2 = 4 (anchor of f1) to f2 = 0 (anchor of f2)
    np.testing.assert_allclose(F[:, 1], np.linspace(4, 0, 21), atol=1e-8)
    # the 21-point staircase under-covers the continuous front by a known sliver:
    # each step loses ∫ over [f1_i, f1_{i+1}] of (f2_i - f2(a)) da, computed in closed form
    x = 2 - np.sqrt(np.linspace(4, 0, 21))  # the front points' x, so f1 = x², f2 = (x - 2)²

    def primitive(a):  # ∫ (2 - √a)² da = 4a - (8/3) a^1.5 + a²/2
        return 4 * a - 8 / 3 * a**1.5 + a**2 / 2

    f1, f2 = x**2, (x - 2) ** 2
    loss = sum(f2[i] * (f1[i + 1] - f1[i]) - (primitive(f1[i + 1]) - primitive(f1[i]))
               for i in range(20))
    reference = np.array([4.4, 4.4])
    # 21 front points converged to IPOPT's tol = 1e-10 move the hypervolume (16.7) by ~1e-10
    # relative; measured 7e-13
    assert hypervolume_2d(F, reference) == pytest.approx(analytic_hv - loss, rel=1e-9)
    # history: normalised hypervolume with ideal (0, 0) and nadir (4, 4) -> scale 1/16
    assert r.history[-1][1] == pytest.approx(hypervolume_2d(F, reference) / 16, rel=1e-9)
    assert r.certificate["kkt_residual"] < 1e-8
    assert len(r.certificate["kkt_residuals"]) == 21


class FlatInY(Family):
    """``f1 = x²`` (flat in y), ``f2 = (x - 1)² + y²``, ``f3 = (y - 1)²``."""

    name = "test_flat_in_y"
    description = "three objectives, the first independent of y"
    parameters = (Parameter("x", 0.0), Parameter("y", 0.0))
    outputs = (Output("f1"), Output("f2"), Output("f3"))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        x, y = values["x"], values["y"]
        return {"f1": x**2, "f2": (x - 1) ** 2 + y**2, "f3": (y - 1) ** 2}


def flat_in_y_front(budget: int = 20000):
    """The 5-point ε sweep of FlatInY on [-1, 2] x [-0.5, 4]; (X, F, result).

    The Pareto set is the square 0 <= x, y <= 1 (a point outside it is dominated by its projection
    onto it: each coordinate moved towards [0, 1] lowers two objectives and leaves the third); the
    front is the surface f2 = (1 - √f1)² + (1 - √f3)², 0 <= f1, f3 <= 1. Minimising f1 alone leaves y
    anywhere in [-0.5, 4] (IPOPT ends at y = 2.75 from seed 0's first start): a weakly optimal
    anchor; so are the f3 anchor (x free) and every ε-subproblem whose f2 bound is slack (x = 0).
    """
    r = solve(Problem("flat_in_y", FlatInY(), {}, [Variable("x", -1, 2), Variable("y", -0.5, 4)],
                      [Objective("f1"), Objective("f2"), Objective("f3")]),
              SolverPreset("ipopt", "casadi.ipopt", budget=budget,
                           options={"starts": 2, "points": 5}), 0)
    X = np.array([[p["x"]["x"], p["x"]["y"]] for p in r.pareto])
    F = np.array([[p["objectives"][k] for k in ("f1", "f2", "f3")] for p in r.pareto])
    return X, F, r


def test_ipopt_epsilon_sweep_returns_only_strongly_pareto_optimal_points():
    X, F, r = flat_in_y_front()
    assert r.status == "optimal"
    # every point in the Pareto set: IPOPT's tol 1e-10 (scaled KKT error) puts a strict minimum with
    # curvature >= 2 (box units) within ~1e-10; measured: x >= 1e-3, 0 <= y <= 0.9983 (margin >1e-3)
    assert ((X >= -1e-9) & (X <= 1 + 1e-9)).all(), X
    # on the analytic front (an identity once 0 <= x, y <= 1; measured 1e-16)
    np.testing.assert_allclose(F[:, 1], (1 - np.sqrt(F[:, 0])) ** 2 + (1 - np.sqrt(F[:, 2])) ** 2,
                               atol=1e-9)
    # the front reaches every objective's minimum 0: f2's anchor (1, 0) is a strict minimiser and
    # is kept as IPOPT found it (measured 7e-23); the f1 and f3 anchors come from the second stage,
    # which may give up LEX_TOL of a payoff range, at most f1 <= 4 and f3 <= 9 on this box
    # (measured 1.0e-6 and 3.1e-6)
    assert F[:, 1].min() < 1e-12
    assert F[:, 0].min() <= 4 * LEX_TOL and F[:, 2].min() <= 9 * LEX_TOL
    # each point's certificate is of the subproblem it solves (a second stage's where it ran)
    assert r.certificate["kkt_residual"] < 1e-8
    assert len(r.certificate["kkt_residuals"]) == len(r.pareto)


def test_without_the_second_stage_the_sweep_keeps_dominated_points(monkeypatch):
    # the mutation the test above must catch: every first-stage point taken as a strict minimiser
    monkeypatch.setattr(nlp, "strict_minimum", lambda *args: True)
    X, F, _ = flat_in_y_front()
    outside = np.maximum(np.maximum(-X, X - 1), 0).max(axis=1)
    assert outside.max() > 0.1  # measured 1.75: the f1 anchor at y = 2.75, f = (0, 8.55, 3.05)
    # and that point is dominated by its projection (x, min(y, 1)) on the Pareto set
    worst = X[np.argmax(outside)]
    y = min(worst[1], 1.0)
    projected = np.array([worst[0] ** 2, (worst[0] - 1) ** 2 + y**2, (y - 1) ** 2])
    assert (projected <= F[np.argmax(outside)]).all() and (projected < F[np.argmax(outside)]).any()


@pytest.mark.parametrize("budget", [30, 100, 200])
def test_the_sweep_keeps_the_budget_through_its_second_stages(budget):
    # 30: inside the anchors' first stages; 100 and 200: among the second stages and the ε grid
    # (the whole sweep takes 226 objective calls)
    _, _, r = flat_in_y_front(budget)
    assert r.status == "budget" and r.n_evaluations == budget
    assert r.history[-1][0] == budget


# ------------------------------------------------------------- acceptable-level exits
def degenerate_problem(objectives: list[Objective]) -> Problem:
    """x² + y² == 0 on [-2, 2]²: the origin is the only feasible point, and there ∇h = 0 while
    ∇(x + y) = (1, 1), so no multiplier satisfies the KKT conditions (LICQ and MFCQ fail). IPOPT
    cannot drive its dual infeasibility to its tolerance and stops at its acceptable level."""
    return Problem("degenerate", Quadratic(), {}, [Variable("x", -2.0, 2.0), Variable("y", -2.0, 2.0)],
                   objectives, [Constraint("r2", equal=0.0)])


def test_an_acceptable_level_exit_is_acceptable_not_optimal():
    r = solve(degenerate_problem([Objective("s")]), IPOPT, seed=0)
    assert r.certificate["ipopt"]["return_status"] == "Solved_To_Acceptable_Level"
    assert r.status == "acceptable" and r.ok
    # feasible: |h| = x² + y² <= FEASIBILITY_TOL = 1e-8 allows a radius up to 1e-4 (measured 7e-13)
    np.testing.assert_allclose(xy(r), 0.0, atol=1e-4)
    # no multiplier exists at the origin, so the KKT check cannot certify it (measured 0.39)
    assert r.certificate["kkt_residual"] > KKT_TOL


def test_an_epsilon_sweep_with_acceptable_subproblems_is_acceptable():
    # objectives x + y and (x - 2)² + y² on the single feasible point: every subproblem ends at
    # the origin, f = (0, 4), at IPOPT's acceptable level
    r = solve(degenerate_problem([Objective("s"), Objective("f2")]),
              SolverPreset("ipopt", "casadi.ipopt", budget=2000, options={"starts": 2, "points": 3}), 0)
    assert r.status == "acceptable" and r.ok
    F = np.array([[p["objectives"]["s"], p["objectives"]["f2"]] for p in r.pareto])
    # radius <= 1e-4 (feasibility, as above) moves s by <= 1.5e-4 and f2 by <= 4.1e-4 (measured 4e-9)
    np.testing.assert_allclose(F, np.tile([0.0, 4.0], (len(F), 1)), atol=5e-4)


def test_a_converged_claim_the_kkt_check_contradicts_is_not_optimal():
    """A local solver that says it converged at a point the independent KKT check finds far from
    stationary (SLSQP stopping on its ftol 3 g short of a ballast bound did this) gives a feasible run,
    not an optimal one. x² + y² on [-1, 1]² claimed at (0.5, 0): the gradient (1, 0) has no active
    bound to balance it, so the residual is of order 1 (the check's scale), far above CLAIM_TOL."""
    from workbench.solvers.certificate import CLAIM_TOL

    problem = Problem("claim", Quadratic(), {}, [Variable("x", -1.0, 1.0), Variable("y", -1.0, 1.0)],
                      [Objective("f1")], [])

    def claims(u0, budget, at=(0.75, 0.5)):  # box units: x = 0.5, y = 0
        return nlp.LocalRun(np.array(at), 1, converged=True, out_of_budget=False, message="claims success")

    r = nlp._single(problem, SolverPreset("slsqp", "scipy.slsqp", budget=10), 0, claims, {"starts": 1,
                    "sampling": "lhs"})
    assert r.certificate["kkt_residual"] > CLAIM_TOL
    assert r.status == "feasible" and "KKT check at the point fails" in r.message
    # at the true minimum the same claim is believed (residual 0 there, exactly stationary)
    r = nlp._single(problem, SolverPreset("slsqp", "scipy.slsqp", budget=10), 0,
                    lambda u0, budget: claims(u0, budget, at=(0.5, 0.5)), {"starts": 1, "sampling": "lhs"})
    assert r.status == "optimal" and r.certificate["kkt_residual"] <= KKT_TOL
