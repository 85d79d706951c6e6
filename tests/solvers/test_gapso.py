"""The GA-PSO hybrid (book Sec. 5.3): closed-form optima, budget, determinism, structure."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.core.problem import Problem as PymooBase
from pymoo.optimize import minimize

from workbench.solvers import SolverPreset, solve
from workbench.solvers.gapso import GAPSO


def preset(budget: int = 2000, **options) -> SolverPreset:
    return SolverPreset("gapso", "workbench.gapso", budget=budget, options=options)


def test_bound_constrained_rosenbrock(rosenbrock_bound):
    r = solve(rosenbrock_bound, preset(), seed=0)
    assert r.objectives["f"] == pytest.approx(0.25, abs=1e-3)  # (0.5, 0.25) on the bound


class _Sphere(PymooBase):
    def __init__(self) -> None:
        super().__init__(n_var=3, n_obj=1, xl=-1.0, xu=1.0, elementwise=False)

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"] = np.sum(X**2, axis=1)


def test_the_elite_moves_by_pso_and_the_rest_are_children_at_rest():
    algo = GAPSO(pop_size=10, ga_fraction=0.3)
    minimize(_Sphere(), algo, ("n_gen", 3), seed=0, copy_algorithm=False)
    F = algo.best.get("F")[:, 0]
    order = np.argsort(F, kind="stable")
    algo._infill()
    assert np.all(algo.V[order[7:]] == 0.0)  # the 3 worst became GA children, at rest
    # the rest of the elite make PSO moves (the best may sit still at pbest = gbest)
    assert np.all(np.any(algo.V[order[1:7]] != 0.0, axis=1))


def test_personal_bests_never_get_worse():
    algo = GAPSO(pop_size=10)
    problem = _Sphere()
    minimize(problem, algo, ("n_gen", 2), seed=1, copy_algorithm=False)
    before = algo.best.get("F")[:, 0].copy()
    algo.next()
    after = algo.best.get("F")[:, 0]
    assert np.all(after <= before)
    np.testing.assert_allclose(after, np.sum(algo.best.get("X") ** 2, axis=1))
