"""What every adapter promises: determinism, NaN-safe models, result conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.result import Result
from workbench.solvers import ALGORITHMS, SolverFailure, SolverPreset, register, solve
from workbench.solvers.base import is_numerical_failure

SMALL = {"pymoo.ga": {"pop_size": 20}, "pymoo.de": {"pop_size": 20}, "pymoo.pso": {"pop_size": 20},
         "pymoo.nsga2": {"pop_size": 20}, "pymoo.nsga3": {"pop_size": 20}, "casadi.ipopt": {"starts": 3},
         "scipy.slsqp": {"starts": 3}, "workbench.ica": {"countries": 20, "decades": 1000},
         "workbench.gapso": {"pop_size": 20}}


def small(algorithm: str, budget: int = 400) -> SolverPreset:
    return SolverPreset(algorithm, algorithm, budget=budget, options=SMALL[algorithm])


def test_every_registered_algorithm_is_covered_here():
    # designs and the CoG estimator serve one family each and are tested in tests/problems
    assert {name for name, a in ALGORITHMS.items() if a.kind not in ("design", "estimator")} == set(SMALL)
    assert {name for name, a in ALGORITHMS.items() if a.multi_objective} == {
        "pymoo.nsga2", "pymoo.nsga3", "casadi.ipopt"}


def test_every_algorithm_has_the_kind_it_is():
    assert {name for name, a in ALGORITHMS.items() if a.kind == "gradient"} == {"casadi.ipopt", "scipy.slsqp"}
    assert {name for name, a in ALGORITHMS.items() if a.kind == "design"} == {
        "passive", "hinf", "musyn", "lqg", "mpc", "semi_active"}
    assert {name for name, a in ALGORITHMS.items() if a.kind == "estimator"} == {"cog.wls"}
    assert all(name == a.name for name, a in ALGORITHMS.items())


#: Algorithms that need two or more objectives (their precheck refuses one).
SEVERAL_OBJECTIVES = {"pymoo.nsga3"}
#: Algorithms that take a single-objective problem.
SINGLE = sorted(set(SMALL) - SEVERAL_OBJECTIVES)
CASES = [(a, "circle") for a in SINGLE] + [
    (a, "biobjective") for a in sorted(SMALL) if ALGORITHMS[a].multi_objective]


@pytest.mark.parametrize(("algorithm", "problem_name"), CASES)
def test_same_seed_same_result_bit_for_bit(request, algorithm, problem_name):
    problem = request.getfixturevalue(problem_name)
    a, b = solve(problem, small(algorithm), 7), solve(problem, small(algorithm), 7)
    assert a.x == b.x and a.objectives == b.objectives and a.history == b.history
    assert a.pareto == b.pareto and a.n_evaluations == b.n_evaluations
    assert a.status == b.status and a.certificate == b.certificate
    if algorithm.startswith("pymoo."):  # (gradient solvers may well agree from other starts)
        c = solve(problem, small(algorithm), 8)
        assert (c.x, c.pareto, c.history) != (a.x, a.pareto, a.history)


@pytest.mark.parametrize("algorithm", SINGLE)
def test_a_model_that_returns_nan_crashes_no_solver(sqrt_problem, algorithm):
    # (√x - 1)² + y² is NaN for x < 0, a third of the box; the optimum is (1, 0)
    r = solve(sqrt_problem, small(algorithm, budget=1000), 0)
    assert r.status in ("optimal", "feasible"), r.message
    assert r.objectives["f"] < 1e-2 and math.isfinite(r.objectives["f"])
    np.testing.assert_allclose([r.x["x"], r.x["y"]], [1, 0], atol=0.1)
    Result.from_json(r.to_json())  # no NaN anywhere: the JSON is strict


@pytest.mark.parametrize(("algorithm", "tol"), [("casadi.ipopt", 1e-8), ("scipy.slsqp", 1e-5)])
def test_gradient_solvers_reach_the_optimum_through_nan_regions(sqrt_problem, algorithm, tol):
    r = solve(sqrt_problem, small(algorithm, budget=1000), 0)
    assert r.status == "optimal"
    np.testing.assert_allclose([r.x["x"], r.x["y"]], [1, 0], atol=tol)


@pytest.mark.parametrize("algorithm", ["pymoo.ga", "casadi.ipopt", "scipy.slsqp"])
def test_infeasible_problem_reports_the_least_infeasible_point(impossible, algorithm):
    r = solve(impossible, small(algorithm), 0)
    assert r.status == "infeasible" and not r.ok
    assert r.history == []
    np.testing.assert_allclose([r.x["x"], r.x["y"]], [2, 2], atol=0.2)
    assert r.constraints["s"]["value"] < 10


@pytest.mark.parametrize("algorithm", SINGLE)
def test_history_conventions(circle, algorithm):
    r = solve(circle, small(algorithm), 0)
    evaluations = [e for e, _ in r.history]
    values = [v for _, v in r.history]
    assert evaluations == sorted(evaluations) and evaluations[-1] == r.n_evaluations
    assert values == sorted(values, reverse=True)  # best so far of a minimised objective
    assert values[-1] == r.objectives["f1"]
    assert r.n_evaluations <= 400
    assert set(r.certificate) >= {"kkt_residual", "active", "multipliers", "max_violation"}


def test_single_objective_solver_refuses_two_objectives(biobjective):
    with pytest.raises(ValueError, match="single-objective"):
        solve(biobjective, small("pymoo.ga"), 0)


@pytest.mark.parametrize("algorithm", sorted(SEVERAL_OBJECTIVES))
def test_a_several_objective_solver_refuses_one_before_it_runs(circle, algorithm):
    with pytest.raises(ValueError, match="two or more objectives"):
        ALGORITHMS[algorithm].precheck(circle, SMALL[algorithm])


# ----------------------------------------------------- failures: numerical ones are results, bugs raise
THROWAWAY = "test.throwaway"


@pytest.fixture
def throwaway():
    """Register an adapter under THROWAWAY for one test (``throwaway(run)``) and remove it after."""
    yield lambda run: register(THROWAWAY, "an adapter that fails on purpose", kind="population")(run)
    ALGORITHMS.pop(THROWAWAY, None)


def _singular(problem):  # a singular linear system: numpy.linalg.LinAlgError
    return np.linalg.solve(np.ones((problem.n_var, problem.n_var)), np.ones(problem.n_var))


def _overflow(problem):  # exp(1000) is beyond a double: OverflowError (an ArithmeticError)
    return math.exp(1000.0 * problem.n_var)


def _no_convergence(problem):  # what an adapter raises when its method gives up
    raise SolverFailure(f"no convergence in {problem.n_var} iterations")


@pytest.mark.parametrize("numerics", [_singular, _overflow, _no_convergence])
def test_a_numerical_failure_is_a_failed_result_with_its_message(circle, throwaway, numerics):
    with pytest.raises(Exception) as raised:  # the failure itself, outside any solver
        numerics(circle)
    assert is_numerical_failure(raised.value)
    throwaway(lambda problem, preset, seed: numerics(problem))
    r = solve(circle, SolverPreset("boom", THROWAWAY), 0)
    assert r.status == "failed" and not r.ok
    assert r.message == f"{type(raised.value).__name__}: {raised.value}"
    assert r.x == {} and r.objectives == {}
    Result.from_json(r.to_json())  # stored like any other result


def _past_the_end(problem):  # one index too far: a bug
    return np.zeros(problem.n_var)[problem.n_var]


def _wrong_type(problem):
    return problem.n_var + None


def _broken_promise(problem):
    assert problem.n_var == 0, "an adapter's own invariant"


def _unfinished(problem):
    raise NotImplementedError("a RuntimeError subclass, and still a bug")


@pytest.mark.parametrize(("bug", "kind"), [(_past_the_end, IndexError), (_wrong_type, TypeError),
                                           (_broken_promise, AssertionError),
                                           (_unfinished, NotImplementedError)])
def test_a_bug_in_an_adapter_propagates(circle, throwaway, bug, kind):
    throwaway(lambda problem, preset, seed: bug(problem))
    with pytest.raises(kind):
        solve(circle, SolverPreset("bug", THROWAWAY), 0)
    assert not is_numerical_failure(kind())


def test_registering_needs_a_known_kind_and_a_new_name(throwaway):
    with pytest.raises(ValueError, match="kind 'metaheuristic' is not allowed; allowed: population"):
        register(THROWAWAY, "no such kind", kind="metaheuristic")(_singular)  # type: ignore[arg-type]
    assert THROWAWAY not in ALGORITHMS
    with pytest.raises(ValueError, match="'pymoo.ga' is registered twice"):
        register("pymoo.ga", "again", kind="population")(_singular)
