"""What the tests of our array algorithms against stock pymoo share."""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.optimize import minimize

from workbench.problems.base import Problem
from workbench.solvers.history import Recorder
from workbench.solvers.pymoo_solvers import BudgetTermination, PymooProblem


def evaluated_batches(problem: Problem, algorithm: Any, seed: int, budget: int) -> list[np.ndarray]:
    """Every batch of points ``algorithm`` evaluates on ``problem`` within ``budget``."""
    recorder, batches = Recorder(problem), []

    class Logged(PymooProblem):
        def _evaluate(self, X, out, *args, **kwargs):
            batches.append(X.copy())
            super()._evaluate(X, out, *args, **kwargs)

    minimize(Logged(problem, recorder), algorithm, BudgetTermination(budget, recorder), seed=seed,
             copy_termination=False)
    return batches


def one_round(algorithm: Any) -> Any:
    """A stock pymoo algorithm whose mating loop runs once (duplicates dropped, not refilled)."""
    algorithm.mating.n_max_iterations = 1
    return algorithm
