"""pymoo metaheuristics: GA, DE, PSO (one objective) and NSGA-II (two or more).

All four share one vectorised pymoo problem (:class:`PymooProblem`: the whole
population in one ``problem.evaluate`` call), one budget termination
(:class:`BudgetTermination`) and one run loop (:func:`run_pymoo`); an adapter
only builds its pymoo algorithm from the validated options.

pymoo sees ``F = sign * F`` (it minimises) and the inequality rows
``[G - tol, |H| - tol, domain]`` (``tol`` = ``FEASIBILITY_TOL``) so that its idea of feasibility is
:func:`workbench.solvers.history.violation`'s.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.algorithms.soo.nonconvex.pso import PSO
from pymoo.core.algorithm import Algorithm
from pymoo.core.callback import Callback
from pymoo.core.problem import Problem as _PymooBase
from pymoo.core.termination import Termination
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.optimize import minimize

from workbench.problems.base import FEASIBILITY_TOL, Problem
from workbench.result import Result
from workbench.solvers.base import Option, SolverPreset, make_result, register, resolve_options
from workbench.solvers.certificate import kkt
from workbench.solvers.history import Recorder, violation


class PymooProblem(_PymooBase):
    """A workbench problem as a vectorised pymoo problem that feeds a :class:`Recorder`."""

    def __init__(self, problem: Problem, recorder: Recorder) -> None:
        ineq, eq = problem.constraint_rows()
        super().__init__(n_var=problem.n_var, n_obj=problem.n_obj,
                         n_ieq_constr=len(ineq) + len(eq) + 1,
                         xl=problem.lower, xu=problem.upper, elementwise=False)
        self.problem = problem
        self.recorder = recorder

    def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        ev = self.problem.evaluate(X)
        out["F"] = ev.F * self.problem.sign
        out["G"] = np.column_stack([ev.G - FEASIBILITY_TOL, np.abs(ev.H) - FEASIBILITY_TOL, ev.domain])
        self.recorder.observe(X, ev.F, violation(ev))


class BudgetTermination(Termination):
    """Stop before a generation would take the evaluations past ``budget``.

    The next generation is assumed to cost as much as the largest one so far,
    so ``n_evaluations <= budget`` always (the first population, ``pop_size``
    points, is checked against the budget when the preset is validated).
    """

    def __init__(self, budget: int, recorder: Recorder) -> None:
        super().__init__()
        self.budget = budget
        self.recorder = recorder

    def _update(self, algorithm: Algorithm) -> float:
        used = self.recorder.n_eval
        return 1.0 if used + self.recorder.max_batch > self.budget else used / self.budget


class FrontCallback(Callback):
    """After each generation, hand the feasible non-dominated set to the recorder."""

    def __init__(self, recorder: Recorder) -> None:
        super().__init__()
        self.recorder = recorder

    def notify(self, algorithm: Algorithm) -> None:
        self.recorder.front(feasible_front(algorithm)[1])


def feasible_front(algorithm: Algorithm) -> tuple[np.ndarray, np.ndarray]:
    """``(X, raw F)`` of the feasible points of the algorithm's current optimum set."""
    opt = algorithm.opt
    sign = algorithm.problem.problem.sign
    if opt is None or not len(opt):
        n, m = algorithm.problem.n_var, algorithm.problem.n_obj
        return np.zeros((0, n)), np.zeros((0, m))
    X, F, feas = opt.get("X", "F", "FEAS")
    keep = np.asarray(feas, dtype=bool).ravel()
    return X[keep], F[keep] * sign


def deb_cost(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """One number per point whose order is Deb's feasibility rules (Deb 2000).

    A feasible point (``CV <= 0``) costs its objective ``F``; an infeasible one
    costs the worst feasible objective of the set plus its violation, or its
    violation alone when no point of the set is feasible. So every feasible
    point beats every infeasible one, feasible points are ranked by objective
    and infeasible ones by violation (Deb's parameterless penalty). Algorithms
    that do arithmetic on costs (the ICA's empire powers) use it as their cost.

    Parameters
    ----------
    F, CV
        Objective (minimised, shape ``(n,)``) and pymoo's aggregated constraint
        violation (shape ``(n,)``) of the same points.
    """
    F, CV = np.asarray(F, dtype=float).ravel(), np.asarray(CV, dtype=float).ravel()
    feasible = CV <= 0.0
    worst = F[feasible].max() if feasible.any() else 0.0
    return np.where(feasible, F, worst + CV)


def run_pymoo(problem: Problem, preset: SolverPreset, seed: int, algorithm: Algorithm) -> Result:
    """Run a pymoo ``algorithm`` on ``problem`` within ``preset.budget`` evaluations.

    One objective: the result is the best feasible point evaluated (else the
    least infeasible one), with a KKT certificate. Several: the feasible
    non-dominated set of the final population is the result's Pareto set.
    """
    recorder = Recorder(problem)
    multi = problem.n_obj > 1
    extra = {"callback": FrontCallback(recorder)} if multi else {}
    minimize(PymooProblem(problem, recorder), algorithm, BudgetTermination(preset.budget, recorder),
             seed=int(seed), verbose=False, copy_algorithm=False, copy_termination=False,
             **extra)
    status = "feasible" if recorder.feasible else "infeasible"
    message = f"{algorithm.n_gen - 1} generations"
    if multi:
        X, _ = feasible_front(algorithm)
        return make_result(problem, preset, seed, x=None if len(X) else recorder.least_infeasible_x,
                           status=status, n_evaluations=recorder.n_eval,
                           history=recorder.history(), message=message,
                           pareto_X=X if len(X) else None)
    x = recorder.best_x
    return make_result(problem, preset, seed, x=x, status=status, n_evaluations=recorder.n_eval,
                       history=recorder.history(), certificate=kkt(problem, x), message=message)


# ------------------------------------------------------------------ options
def _pop(default: int, minimum: int = 2) -> Option:
    return Option(default, "population size (points evaluated per generation)", minimum=minimum)


_VARIATION = {
    "crossover_prob": Option(0.9, "probability that a mating pair is recombined (SBX)",
                             minimum=0.0, maximum=1.0),
    "crossover_eta": Option(15.0, "SBX distribution index: larger keeps children near parents",
                            minimum=1.0),
    "mutation_eta": Option(20.0, "polynomial-mutation distribution index", minimum=1.0),
}


def _variation(options: dict[str, Any]) -> dict[str, Any]:
    """SBX crossover and polynomial mutation built from the shared options."""
    return {"crossover": SBX(prob=options["crossover_prob"], eta=options["crossover_eta"]),
            "mutation": PM(eta=options["mutation_eta"])}


DE_VARIANTS = ("DE/rand/1/bin", "DE/best/1/bin", "DE/rand/2/bin", "DE/best/2/bin",
               "DE/target-to-best/1/bin", "DE/rand/1/exp", "DE/best/1/exp")


# ------------------------------------------------------------------ adapters
@register("pymoo.ga", "pymoo genetic algorithm (SBX crossover, polynomial mutation)",
          options={"pop_size": _pop(50), **_VARIATION})
def ga(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """Genetic algorithm: tournament selection, SBX, polynomial mutation, no duplicates."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed,
                     GA(pop_size=o["pop_size"], eliminate_duplicates=True, **_variation(o)))


@register("pymoo.de", "pymoo differential evolution",
          options={"pop_size": _pop(40, minimum=4),
                   "variant": Option("DE/rand/1/bin", "DE/<base>/<differences>/<crossover>",
                                     choices=DE_VARIANTS),
                   "CR": Option(0.9, "crossover rate", minimum=0.0, maximum=1.0),
                   "F": Option(0.8, "differential weight", minimum=0.0, maximum=2.0)})
def de(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """Differential evolution (Storn & Price) with pymoo's variants."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed,
                     DE(pop_size=o["pop_size"], variant=o["variant"], CR=o["CR"], F=o["F"]))


@register("pymoo.pso", "pymoo particle swarm optimisation",
          options={"pop_size": _pop(40),
                   "w": Option(0.9, "inertia weight", minimum=0.0),
                   "c1": Option(2.0, "cognitive weight (pull to the particle's best)", minimum=0.0),
                   "c2": Option(2.0, "social weight (pull to the swarm's best)", minimum=0.0),
                   "adaptive": Option(True, "adapt w, c1, c2 during the run (fuzzy rules)"),
                   "max_velocity_rate": Option(0.2, "largest step as a fraction of each "
                                                    "variable's range", minimum=0.0)})
def pso(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """Particle swarm optimisation, Latin-hypercube initial swarm."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed, PSO(**o))


@register("pymoo.nsga2", "pymoo NSGA-II (non-dominated sorting, crowding distance)",
          multi_objective=True, options={"pop_size": _pop(100), **_VARIATION})
def nsga2(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """NSGA-II for two or more objectives; one objective works too (a plain GA)."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed,
                     NSGA2(pop_size=o["pop_size"], eliminate_duplicates=True, **_variation(o)))
