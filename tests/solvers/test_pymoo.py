"""The metaheuristics (pymoo GA, DE, PSO, NSGA-II; our ICA and GA-PSO) against closed-form
optima and the analytic Pareto front."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.algorithms.soo.nonconvex.pso import PSO
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from tests.solvers.pymoo_checks import evaluated_batches, one_round
from workbench.problems.base import Constraint, Objective, Problem
from workbench.solvers import SolverPreset, solve
from workbench.solvers.pymoo_solvers import (
    DE_VARIANTS,
    ArrayDE,
    ArrayGA,
    ArrayNSGA2,
    ArrayPSO,
)

METAHEURISTICS = ["pymoo.ga", "pymoo.de", "pymoo.pso", "workbench.ica", "workbench.gapso"]
RUN_TO_BUDGET = {"workbench.ica": {"decades": 1000}}  # ICA's decade limit would end it first


def preset(algorithm: str, budget: int = 2000, **options) -> SolverPreset:
    return SolverPreset(algorithm, algorithm, budget=budget,
                        options={**RUN_TO_BUDGET.get(algorithm, {}), **options})


@pytest.mark.parametrize(("algorithm", "tol"), [("pymoo.ga", 1e-2), ("pymoo.de", 1e-3),
                                                ("pymoo.pso", 1e-3), ("workbench.ica", 1e-3),
                                                ("workbench.gapso", 1e-3)])
def test_metaheuristics_get_near_the_constrained_optimum(circle, algorithm, tol):
    r = solve(circle, preset(algorithm), seed=0)
    assert r.status == "feasible"
    assert r.objectives["f1"] == pytest.approx(0.5, abs=tol)  # closed form: (0.5, 0.5)
    assert r.x["x"] + r.x["y"] >= 1 - 1e-6
    np.testing.assert_allclose([r.x["x"], r.x["y"]], [0.5, 0.5], atol=10 * tol**0.5)


@pytest.mark.parametrize("algorithm", METAHEURISTICS)
def test_metaheuristics_respect_the_sense_of_a_maximised_objective(maximise_on_disk, algorithm):
    r = solve(maximise_on_disk, preset(algorithm), seed=1)
    assert r.objectives["s"] == pytest.approx(2**0.5, abs=2e-2)  # max x + y in the unit disk
    values = [v for _, v in r.history]
    assert values == sorted(values)  # best so far only grows for a maximised objective
    assert values[-1] == r.objectives["s"]


@pytest.mark.parametrize("algorithm", ["pymoo.de", "pymoo.pso", "workbench.ica", "workbench.gapso"])
def test_the_rosenbrock_valley_floor_is_found(rosenbrock, algorithm):
    r = solve(rosenbrock, preset(algorithm, budget=3000), seed=0)
    assert r.objectives["f"] < 1e-3  # minimum 0 at (1, 1)
    np.testing.assert_allclose([r.x["x"], r.x["y"]], [1, 1], atol=0.1)


POPULATION_BASED = [a for a in METAHEURISTICS if a != "workbench.ica"]  # ICA: test_ica.py (decades)


@pytest.mark.parametrize("algorithm", [*POPULATION_BASED, "pymoo.nsga2"])
@pytest.mark.parametrize("budget", [100, 1234])
def test_budget_is_never_exceeded(circle, algorithm, budget):
    r = solve(circle, preset(algorithm, budget=budget, pop_size=40), seed=0)
    # whole generations only: stop before one would pass the budget
    assert budget - 40 < r.n_evaluations <= budget
    assert r.history[-1][0] == r.n_evaluations


def test_history_has_one_entry_per_generation(circle):
    r = solve(circle, preset("pymoo.de", budget=400, pop_size=40), seed=0)
    evaluations = [e for e, _ in r.history]
    assert evaluations == list(range(40, 401, 40))[-len(evaluations):]
    values = [v for _, v in r.history]
    assert values == sorted(values, reverse=True)  # best feasible so far, minimised
    assert values[-1] == r.objectives["f1"]


def test_no_feasible_point_is_reported_as_infeasible(impossible):
    r = solve(impossible, preset("pymoo.de", budget=400), seed=0)
    assert r.status == "infeasible" and not r.ok
    assert r.history == []  # no feasible objective to record
    np.testing.assert_allclose([r.x["x"], r.x["y"]], [2, 2], atol=0.1)  # least infeasible


def test_nsga2_front_matches_the_analytic_front(biobjective, hypervolume_2d, analytic_hv):
    r = solve(biobjective, preset("pymoo.nsga2", budget=6000), seed=0)
    assert r.status == "feasible" and len(r.pareto) == 100
    F = np.array([[p["objectives"]["f1"], p["objectives"]["f2"]] for p in r.pareto])
    # on the analytic front √f2 = 2 - √f1; nothing can lie beyond it
    gap = np.sqrt(F[:, 1]) - (2 - np.sqrt(F[:, 0]))
    assert gap.min() > -1e-9 and gap.mean() < 5e-3
    assert F.min(axis=0) == pytest.approx([0, 0], abs=1e-3)  # reaches both anchors
    hv = hypervolume_2d(F, np.array([4.4, 4.4]))
    assert analytic_hv * (1 - 1e-2) < hv < analytic_hv
    history = [v for _, v in r.history]
    assert history[-1] > history[0]


def test_nsga2_history_is_the_normalised_hypervolume_of_its_front(biobjective, hypervolume_2d):
    r = solve(biobjective, preset("pymoo.nsga2", budget=2000, pop_size=50), seed=3)
    F = np.array([[p["objectives"]["f1"], p["objectives"]["f2"]] for p in r.pareto])
    ideal, nadir = F.min(axis=0), F.max(axis=0)
    expected = hypervolume_2d((F - ideal) / (nadir - ideal), np.array([1.1, 1.1]))
    # two exact 2-D hypervolume sweeps of the same points: sums of <= 50 positive products
    assert r.history[-1] == [float(r.n_evaluations), pytest.approx(expected, rel=1e-12)]
    evaluations = [e for e, _ in r.history]  # one entry per generation (its unique children)
    assert evaluations[0] == 50 and evaluations == sorted(set(evaluations))
    assert 2000 - 50 < r.n_evaluations <= 2000


# ------------------------------------------------------------------ our arrays vs stock pymoo
def _variation():
    return {"crossover": SBX(prob=0.9, eta=15.0), "mutation": PM(eta=20.0)}


PAIRS = {  # name -> (stock pymoo algorithm, ours), both with pop_size 20
    "ga": (lambda: one_round(GA(pop_size=20, **_variation())), lambda: ArrayGA(20, **_variation())),
    "nsga2": (lambda: one_round(NSGA2(pop_size=20, **_variation())),
              lambda: ArrayNSGA2(20, **_variation())),
    **{v: (lambda v=v: DE(pop_size=20, variant=v, CR=0.9, F=0.8), lambda v=v: ArrayDE(20, v, 0.9, 0.8))
       for v in DE_VARIANTS},
    **{f"pso{'' if a else ' (fixed weights)'}": (
        lambda a=a: PSO(pop_size=20, w=0.9, c1=2.0, c2=2.0, adaptive=a, max_velocity_rate=0.2),
        lambda a=a: ArrayPSO(20, 0.9, 2.0, 2.0, a, 0.2)) for a in (True, False)},
}
SINGLE = ["ga", "DE/rand/1/bin", "pso", "pso (fixed weights)"]


@pytest.mark.parametrize(("name", "problem_name"),
                         [(n, "circle") for n in PAIRS]
                         + [(n, p) for n in SINGLE for p in ("impossible", "sqrt_problem")]
                         + [("nsga2", "biobjective"), ("nsga2", "biobjective_constrained")])
def test_our_array_algorithms_evaluate_the_points_stock_pymoo_does(request, name, problem_name):
    # same operators, the same random numbers in the same order: the same points, bit for bit
    problem = request.getfixturevalue(problem_name)
    stock, ours = PAIRS[name]
    for seed in (0, 1):
        expected, got = (evaluated_batches(problem, stock(), seed, 400),
                         evaluated_batches(problem, ours(), seed, 400))
        assert len(got) == len(expected) > 5
        for a, b in zip(expected, got):
            np.testing.assert_array_equal(b, a)


@pytest.fixture
def biobjective_constrained(biobjective) -> Problem:
    """The biobjective problem with x + y >= 1: infeasible points in every generation."""
    return Problem("biobjective_constrained", biobjective.family, {}, biobjective.variables,
                   [Objective("f1"), Objective("f2")], [Constraint("s", lower=1.0)])
