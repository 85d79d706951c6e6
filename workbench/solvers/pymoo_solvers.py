"""pymoo metaheuristics: GA, DE, PSO (one objective), NSGA-II and NSGA-III (two or more).

All five share one vectorised pymoo problem (:class:`PymooProblem`: the whole
population in one ``problem.evaluate`` call), one budget termination
(:class:`BudgetTermination`) and one run loop (:func:`run_pymoo`); an adapter
only builds its algorithm from the validated options.

The algorithms are pymoo's, with the population kept in arrays
(:class:`ArrayAlgorithm`) instead of pymoo's ``Population`` of ``Individual``
objects: reading or writing an attribute of those loops over the points in
Python, which cost about three times the vectorised model per generation on
``damper_tuning``. Each one calls pymoo's own operators (sampling, SBX,
polynomial mutation, DE's differential and crossovers, the PSO velocity
equation, non-dominated sorting, crowding distance) and draws the same random
numbers in the same order, so a seed gives the same points as the stock pymoo
algorithm (``tests/solvers/test_pymoo.py`` checks this, point for point). One
difference, in GA and NSGA-II: a generation evaluates the children of one
mating round less those that repeat a point, where pymoo mates again (up to 100
rounds, each as costly as the first) until it has ``pop_size`` new ones; the
stock algorithms with ``mating.n_max_iterations = 1`` are ours. NSGA-III's survival is pymoo's
``ReferenceDirectionSurvival`` itself, handed the arrays as a ``Population`` (its niching is not
vectorised in pymoo either, and it costs little beside a ride model).

pymoo sees ``F = sign * F`` (it minimises) and the inequality rows
``[G - tol, |H| - tol, domain]`` (``tol`` = ``FEASIBILITY_TOL``) so that its idea of feasibility is
:func:`workbench.solvers.history.violation`'s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pymoo.algorithms.soo.nonconvex.de import de_differential
from pymoo.algorithms.soo.nonconvex.pso import (
    S1_exploration,
    S2_exploitation,
    S3_convergence,
    S4_jumping_out,
)
from pymoo.core.algorithm import Algorithm
from pymoo.core.callback import Callback
from pymoo.core.problem import Problem as _PymooBase
from pymoo.core.termination import Termination
from pymoo.core.variable import get
from pymoo.operators.crossover.binx import mut_binomial
from pymoo.operators.crossover.expx import mut_exp
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.repair.bounds_repair import repair_random_init
from pymoo.operators.sampling.lhs import LHS
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.selection.rnd import fast_fill_random
from pymoo.optimize import minimize
from pymoo.util.misc import random_permutations, row_at_least_once_true
from pymoo.util.randomized_argsort import randomized_argsort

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

    def arrays(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F, CV)`` of the points ``X`` as pymoo sees them, without pymoo's checks and
        copies: minimised objectives and constraint violation (the sum of the positive
        entries of each row of ``G``, pymoo's default)."""
        out: dict[str, Any] = {}
        self._evaluate(X, out)
        return out["F"], np.maximum(0.0, out["G"]).sum(axis=1)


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


# ------------------------------------------------------------------ pymoo on arrays
def _duplicates(X: np.ndarray, *others: np.ndarray, eps: float = 1e-16) -> np.ndarray:
    """pymoo's duplicate elimination as a mask: the rows of ``X`` within ``eps``
    (Euclidean) of an earlier row of ``X`` or of any row of ``others``."""
    from scipy.spatial.distance import cdist  # SciPy's spatial module loads on first use

    close = cdist(X, np.vstack([X, *others])) <= eps
    close[:, :len(X)] &= np.tri(len(X), k=-1, dtype=bool)
    return close.any(axis=1)


def _pick(a: np.ndarray, b: np.ndarray, a_wins: np.ndarray, b_wins: np.ndarray,
          rng: np.random.Generator) -> np.ndarray:
    """Tournament winners: ``a`` or ``b`` where one wins, else a random one of the two,
    drawn tie by tie in order (pymoo's ``compare``)."""
    winners = np.where(a_wins, a, b)
    for i in np.flatnonzero(~a_wins & ~b_wins):
        winners[i] = rng.choice([a[i], b[i]])
    return winners


def _improved(X: np.ndarray, F: np.ndarray, CV: np.ndarray, X_new: np.ndarray,
              F_new: np.ndarray, CV_new: np.ndarray) -> np.ndarray:
    """pymoo's ``ImprovementReplacement``: where the new point beats the old one by Deb's
    rules and repeats neither an earlier new point nor any old one."""
    feasible, feasible_new = CV <= 0.0, CV_new <= 0.0
    better = ((~feasible & ~feasible_new & (CV_new < CV)) | (~feasible & feasible_new)
              | (feasible & feasible_new & (F_new[:, 0] < F[:, 0])))
    return better & ~_duplicates(X_new, X, eps=0.0)


def _sbx(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, sbx: SBX,
         rng: np.random.Generator) -> np.ndarray:
    """pymoo's SBX (``SBX._do`` with ``cross_sbx``) of the parent pairs ``X[0], X[1]``
    (``(2, n, n_var)``) into two children each: the same random draws and arithmetic, with
    one value of each parameter for all matings and both children's spread factors
    (``calc_betaq``) in one pass."""
    eta, prob_var, prob_exch, prob_bin = get(sbx.eta, sbx.prob_var, sbx.prob_exch, sbx.prob_bin)
    n, n_var = X.shape[1:]
    prob_bin = np.where(rng.random((n, 1)) > prob_exch, 0.0, prob_bin)
    cross = rng.random((n, n_var)) < prob_var
    cross[np.abs(X[0] - X[1]) <= 1.0e-14] = False
    cross[:, xl == xu] = False
    rows, cols = np.nonzero(cross)
    p1, p2 = X[0, rows, cols], X[1, rows, cols]
    k = len(p1)
    sm = p1 < p2
    y1, y2 = np.where(sm, p1, p2), np.where(sm, p2, p1)
    rand = np.tile(rng.random(k), 2)
    e = np.full(2 * k, eta)
    delta = y2 - y1
    beta = np.concatenate([1.0 + (2.0 * (y1 - xl[cols]) / delta),
                           1.0 + (2.0 * (xu[cols] - y2) / delta)])
    alpha = 2.0 - np.power(beta, -(e + 1.0))
    inside = np.power(rand * alpha, 1.0 / (e + 1.0))
    outside = np.power(1.0 / (2.0 - rand * alpha), 1.0 / (e + 1.0))
    betaq = np.where(rand <= 1.0 / alpha, inside, np.where(rand > 1.0 / alpha, outside, 0.0))
    c1 = 0.5 * ((y1 + y2) - betaq[:k] * delta)
    c2 = 0.5 * ((y1 + y2) + betaq[k:] * delta)
    child1, child2 = np.where(sm, c1, c2), np.where(sm, c2, c1)
    swap = (rng.random(k) < prob_bin[rows, 0]) ^ (p1 > p2)
    Q = X.copy()
    Q[0, rows, cols], Q[1, rows, cols] = np.where(swap, child2, child1), np.where(swap, child1, child2)
    return np.clip(Q, xl, xu)


def _pm(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, eta: float, at_least_once: bool,
        rng: np.random.Generator) -> np.ndarray:
    """pymoo's polynomial mutation (``mut_pm``) of the rows of ``X``, each variable with
    probability ``min(0.5, 1 / n_var)``: the same random draws and arithmetic, one ``eta``,
    both branches in one pass."""
    mut = rng.random(X.shape) < min(0.5, 1 / X.shape[1])
    if at_least_once:
        mut = row_at_least_once_true(mut, random_state=rng)
    mut[:, xl == xu] = False
    rows, cols = np.nonzero(mut)
    x, lo, hi = X[rows, cols], xl[cols], xu[cols]
    k = len(x)
    rand = rng.random(k)
    e = np.full(2 * k, eta)
    with np.errstate(invalid="ignore"):
        power = np.power(1.0 - np.concatenate([(x - lo) / (hi - lo), (hi - x) / (hi - lo)]), e + 1.0)
        val = np.concatenate([2.0 * rand + (1.0 - 2.0 * rand) * power[:k],
                              2.0 * (1.0 - rand) + 2.0 * (rand - 0.5) * power[k:]])
        q = np.power(val, 1.0 / (e + 1.0))
        deltaq = np.where(rand <= 0.5, q[:k] - 1.0, 1.0 - q[k:])
    Y = X.copy()
    Y[rows, cols] = np.clip(x + deltaq * (hi - lo), lo, hi)
    return np.clip(Y, xl, xu)


def _norm_distances(A: np.ndarray, B: np.ndarray, span: np.ndarray) -> np.ndarray:
    """pymoo's ``norm_eucl_dist``: distances between the rows of ``A`` and ``B`` in box units."""
    return np.sqrt((((A[:, None, :] - B[None, :, :]) / span) ** 2).sum(axis=2))


class ArrayAlgorithm(Algorithm):
    """A pymoo algorithm whose population lives in arrays (see the module docstring).

    A subclass proposes points with :meth:`_first` (the initial ones) and
    :meth:`_ask`, and takes them back evaluated with :meth:`_start` and
    :meth:`_tell`: ``F`` as pymoo minimises it, ``(n, n_obj)``, and ``CV``
    pymoo's constraint violation, ``(n,)``, the sum of the positive constraint
    rows. pymoo keeps the set-up, seeding, termination and callbacks; its
    ``pop`` and ``opt`` stay empty. The problem is a :class:`PymooProblem`.
    """

    problem: PymooProblem

    def next(self) -> None:
        """One generation: propose, evaluate in one call, take in; then pymoo's bookkeeping."""
        first = not self.is_initialized
        if first:
            self._initialize()
        X = self._first() if first else self._ask()
        if len(X):
            self.evaluator.n_eval += len(X)
            (self._start if first else self._tell)(X, *self.problem.arrays(X))
        else:  # as pymoo's GA does when mating finds no new point
            self.termination.force_termination = True
        self.is_initialized = True
        self._post_advance()
        if self.termination.has_terminated():
            self.finalize()

    def _first(self) -> np.ndarray:
        raise NotImplementedError

    def _ask(self) -> np.ndarray:
        raise NotImplementedError

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        raise NotImplementedError

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        raise NotImplementedError


class ArrayGA(ArrayAlgorithm):
    """pymoo's ``GA``: random sampling; binary tournaments (less violation wins, then lower
    ``F``); ``crossover`` then ``mutation`` of ``pop_size`` children, those repeating a
    point dropped; the best ``pop_size`` of parents and children by ``(CV, F)`` survive."""

    def __init__(self, pop_size: int, crossover: SBX, mutation: PM, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.pop_size, self.crossover, self.mutation = pop_size, crossover, mutation
        self.X = self.F = self.CV = np.zeros(0)

    def _first(self) -> np.ndarray:
        X = FloatRandomSampling()._do(self.problem, self.pop_size, random_state=self.random_state)
        return X[~_duplicates(X)]

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        self.X, self.F, self.CV = X, F, CV

    def _ask(self) -> np.ndarray:
        """One round of pymoo's mating: ``pop_size`` children of tournament winners, less
        those that repeat an earlier child or a member of the population."""
        rng, problem = self.random_state, self.problem
        n_matings = math.ceil(self.pop_size / 2)
        n_random = 4 * n_matings  # two parents per mating, two contestants per parent
        P = random_permutations(math.ceil(n_random / len(self.X)), len(self.X), random_state=rng)
        parents = self._tournament(P[:n_random].reshape(-1, 2)).reshape(n_matings, 2)
        X = np.swapaxes(self.X[parents], 0, 1)
        cross = rng.random(n_matings) < get(self.crossover.prob)
        if cross.any():
            X = np.where(cross[:, None], _sbx(X, problem.xl, problem.xu, self.crossover, rng), X)
        children = X.reshape(-1, problem.n_var)
        mutated = _pm(children, problem.xl, problem.xu, get(self.mutation.eta), False, rng)
        mutate = rng.random(len(children)) <= get(self.mutation.prob)
        children = np.where(mutate[:, None], mutated, children)
        return children[~_duplicates(children, self.X)][:self.pop_size]

    def _tournament(self, P: np.ndarray) -> np.ndarray:
        """Winners of the pairs ``P``: less violation if either is infeasible, else lower ``F``."""
        a, b = P[:, 0], P[:, 1]
        infeasible = (self.CV[a] > 0.0) | (self.CV[b] > 0.0)
        va = np.where(infeasible, self.CV[a], self.F[a, 0])
        vb = np.where(infeasible, self.CV[b], self.F[b, 0])
        return _pick(a, b, va < vb, vb < va, self.random_state)

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        X, F, CV = np.vstack([self.X, X]), np.vstack([self.F, F]), np.concatenate([self.CV, CV])
        keep = np.lexsort([F[:, 0], CV])[:self.pop_size]
        self.X, self.F, self.CV = X[keep], F[keep], CV[keep]


class ArrayNSGA2(ArrayGA):
    """pymoo's ``NSGA2``: :class:`ArrayGA`'s mating with tournaments by violation, then
    dominance, then crowding distance; survival (of the first population too) of the
    feasible points by non-dominated rank and crowding distance, then the least infeasible."""

    def __init__(self, pop_size: int, crossover: SBX, mutation: PM, **kwargs: Any) -> None:
        from pymoo.operators.survival.rank_and_crowding import RankAndCrowding  # loads SciPy

        super().__init__(pop_size, crossover, mutation, **kwargs)
        self.survival = RankAndCrowding()
        self.rank = self.crowding = np.zeros(0)

    def front(self) -> tuple[np.ndarray, np.ndarray]:
        """``(X, raw F)`` of the feasible points of rank 0 (pymoo's optimum of NSGA-II)."""
        keep = (self.CV <= 0.0) & (self.rank == 0)
        return self.X[keep], self.F[keep] * self.problem.problem.sign

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        self._survive(X, F, CV, len(X))

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        self._survive(np.vstack([self.X, X]), np.vstack([self.F, F]),
                      np.concatenate([self.CV, CV]), self.pop_size)

    def _survive(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray, n: int) -> None:
        """pymoo's ``RankAndCrowding``: fronts of the feasible points until ``n``, the last
        one cut by crowding distance (ties at random), then the least infeasible points."""
        rank, crowding = np.full(len(X), -1), np.full(len(X), np.nan)
        feasible, infeasible = np.flatnonzero(CV <= 0.0), np.flatnonzero(~(CV <= 0.0))
        infeasible = infeasible[np.argsort(CV[infeasible])]
        n = min(n, len(X))
        m, keep = min(len(feasible), n), []
        if len(feasible):
            Ff = F[feasible]
            for k, front in enumerate(self.survival.nds.do(Ff, n_stop_if_ranked=m)):
                take = np.arange(len(front))
                cut = max(len(keep) + len(front) - m, 0)
                distance = self.survival.crowding_func.do(Ff[front], n_remove=cut)
                if cut:
                    take = randomized_argsort(distance, order="descending", method="numpy",
                                              random_state=self.random_state)[:-cut]
                rank[feasible[front]], crowding[feasible[front]] = k, distance
                keep.extend(feasible[front[take]])
        keep = np.array([*keep, *infeasible[:n - len(keep)]], dtype=int)
        self.X, self.F, self.CV = X[keep], F[keep], CV[keep]
        self.rank, self.crowding = rank[keep], crowding[keep]

    def _tournament(self, P: np.ndarray) -> np.ndarray:
        """Less violation if either is infeasible, else the dominating one, else the larger
        crowding distance (pymoo's ``binary_tournament``)."""
        a, b = P[:, 0], P[:, 1]
        infeasible = (self.CV[a] > 0.0) | (self.CV[b] > 0.0)
        better, worse = (self.F[a] < self.F[b]).any(axis=1), (self.F[b] < self.F[a]).any(axis=1)
        a_dominates, b_dominates = better & ~worse, worse & ~better
        ca, cb = self.crowding[a], self.crowding[b]
        a_wins = np.where(infeasible, self.CV[a] < self.CV[b], a_dominates | (~b_dominates & (ca > cb)))
        b_wins = np.where(infeasible, self.CV[b] < self.CV[a], b_dominates | (~a_dominates & (cb > ca)))
        return _pick(a, b, a_wins, b_wins, self.random_state)


def reference_directions(pop_size: int, n_obj: int) -> np.ndarray:
    """Das–Dennis reference directions on the unit simplex (Das & Dennis 1998; Deb & Jain 2014, NSGA-III):
    the most partitions ``p`` whose ``C(p + n_obj − 1, n_obj − 1)`` directions fit in ``pop_size`` (at least
    one partition: the ``n_obj`` axes). ``(n_dirs, n_obj)``; 91 for 100 points and three objectives."""
    from pymoo.util.ref_dirs import get_reference_directions

    if n_obj < 2:
        raise ValueError(f"NSGA-III needs two or more objectives (its reference directions span them), got "
                         f"{n_obj}: use nsga2 or a single-objective solver")
    p = 1
    while math.comb(p + n_obj, n_obj - 1) <= pop_size:
        p += 1
    return get_reference_directions("das-dennis", n_obj, n_partitions=p)


class ArrayNSGA3(ArrayGA):
    """pymoo's ``NSGA3`` (Deb & Jain 2014): :class:`ArrayGA`'s mating with tournaments by violation, else a
    random winner (pymoo's ``comp_by_cv_then_random``); survival (of the first population too) by pymoo's
    ``ReferenceDirectionSurvival``: the feasible points by non-dominated rank, the last front cut by niching
    on the reference directions (normalised by pymoo's adaptive hyperplane, kept across generations), then
    the least infeasible points."""

    def __init__(self, pop_size: int, ref_dirs: np.ndarray, crossover: SBX, mutation: PM,
                 **kwargs: Any) -> None:
        from pymoo.algorithms.moo.nsga3 import ReferenceDirectionSurvival  # loads SciPy

        super().__init__(pop_size, crossover, mutation, **kwargs)
        self.ref_dirs = ref_dirs
        self.survival = ReferenceDirectionSurvival(ref_dirs)

    def front(self) -> tuple[np.ndarray, np.ndarray]:
        """``(X, raw F)`` of the feasible points no other feasible point dominates (as NSGA-II's)."""
        from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

        feasible = np.flatnonzero(self.CV <= 0.0)
        if not len(feasible):
            return self.X[:0], self.F[:0]
        first = feasible[NonDominatedSorting().do(self.F[feasible], only_non_dominated_front=True)]
        return self.X[first], self.F[first] * self.problem.problem.sign

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        self._survive(X, F, CV)

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        self._survive(np.vstack([self.X, X]), np.vstack([self.F, F]), np.concatenate([self.CV, CV]))

    def _survive(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        from pymoo.core.population import Population

        pop = Population.new("X", X, "F", F, "CV", CV[:, None])
        keep = self.survival.do(self.problem, pop, n_survive=self.pop_size, random_state=self.random_state,
                                return_indices=True)
        self.X, self.F, self.CV = X[keep], F[keep], CV[keep]

    def _tournament(self, P: np.ndarray) -> np.ndarray:
        """Less violation if either is infeasible (a tie at random), else a random one of the two."""
        a, b = P[:, 0], P[:, 1]
        infeasible = (self.CV[a] > 0.0) | (self.CV[b] > 0.0)
        return _pick(a, b, infeasible & (self.CV[a] < self.CV[b]), infeasible & (self.CV[b] < self.CV[a]),
                     self.random_state)


class ArrayDE(ArrayAlgorithm):
    """pymoo's ``DE`` with a ``DE/<selection>/<differences>/<crossover>`` variant: donors
    from pymoo's differential (components outside the bounds re-drawn between the base
    point and the bound), binomial or exponential crossover with the target, polynomial
    mutation of a tenth of the trials; a trial replaces its target when better (Deb's rules)."""

    def __init__(self, pop_size: int, variant: str, CR: float, F: float, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _, self.selection, n_diffs, self.crossover = variant.split("/")
        self.n_parents = 1 + 2 * int(n_diffs)
        self.pop_size, self.cr, self.weight = pop_size, CR, F
        self.X = self.F = self.CV = np.zeros(0)

    def _first(self) -> np.ndarray:
        return FloatRandomSampling()._do(self.problem, self.pop_size, random_state=self.random_state)

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        self.X, self.F, self.CV = X, F, CV

    def _ask(self) -> np.ndarray:
        rng, n, n_var = self.random_state, len(self.X), self.problem.n_var
        P = np.full((n, self.n_parents), -1)
        fixed = {"rand": 0, "best": 1, "target-to-best": 2}[self.selection]
        if self.selection == "target-to-best":
            P[:, 0] = np.arange(n)
        if fixed:
            best = np.lexsort([self.F[:, 0], self.CV])[:1]
            P[:, fixed - 1] = rng.choice(best, replace=True, size=n)
        fast_fill_random(P, n, columns=range(fixed, self.n_parents), Xp=np.arange(n)[:, None],
                         random_state=rng)
        XX = np.swapaxes(self.X[P], 0, 1)
        donor = de_differential(XX, np.full(n, self.weight), np.full(n, False), random_state=rng)
        donor = repair_random_init(donor, XX[0], *self.problem.bounds(), random_state=rng)
        crossover = mut_binomial if self.crossover == "bin" else mut_exp
        M = crossover(n, n_var, np.full(n, self.cr), at_least_once=True, random_state=rng)
        trial = self.X.copy()
        trial[M] = donor[M]
        mutated = _pm(trial, self.problem.xl, self.problem.xu, 20.0, True, rng)
        mutate = rng.random(n) <= 0.1  # pymoo's Variant mutates a tenth of the trials
        trial[mutate] = mutated[mutate]
        return trial

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        better = _improved(self.X, self.F, self.CV, X, F, CV)
        self.X[better], self.F[better], self.CV[better] = X[better], F[better], CV[better]


class ArrayPSO(ArrayAlgorithm):
    """pymoo's ``PSO``: a Latin-hypercube swarm with random velocities; pymoo's velocity
    equation (re-drawn up to 20 times for a particle leaving the bounds, then random
    re-initialisation), polynomial mutation of the best personal best in place of its
    particle's move; personal bests replaced when better (Deb's rules); with ``adaptive``,
    pymoo's fuzzy adaptation of ``w``, ``c1`` and ``c2``."""

    def __init__(self, pop_size: int, w: float, c1: float, c2: float, adaptive: bool,
                 max_velocity_rate: float, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.pop_size, self.w, self.c1, self.c2 = pop_size, w, c1, c2
        self.adaptive, self.max_velocity_rate = adaptive, max_velocity_rate
        self.V_max = np.zeros(0)
        self.X = self.V = self.P = self.F = self.CV = self.S = self.V_next = np.zeros(0)

    def _setup(self, problem: _PymooBase, **kwargs: Any) -> None:
        self.V_max = self.max_velocity_rate * (problem.xu - problem.xl)

    def _first(self) -> np.ndarray:
        return LHS()._do(self.problem, self.pop_size, random_state=self.random_state)

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        """The particles and their personal bests ``P`` (with ``F``, ``CV``), random velocities."""
        self.X, self.P, self.F, self.CV = X, X.copy(), F, CV
        self.V = self.random_state.random(X.shape) * self.V_max[None, :]

    def _ask(self) -> np.ndarray:
        rng, problem, X, P, V = self.random_state, self.problem, self.X, self.P, self.V
        feasible = np.flatnonzero(self.CV <= 0.0)
        best = feasible[np.argmin(self.F[feasible, 0])] if len(feasible) else np.argmin(self.CV)
        S = np.repeat(P[[best]], len(P), axis=0)
        Xp, Vp = self._move(X, P, S, V)
        for _ in range(20):
            m = np.flatnonzero(((Xp < problem.xl) | (Xp > problem.xu)).any(axis=1))
            if not len(m):
                break
            Xp[m], Vp[m] = self._move(X[m], P[m], S[m], V[m])
        Xp = repair_random_init(Xp, X, problem.xl, problem.xu, random_state=rng)
        k = np.lexsort([self.F[:, 0], self.CV])[0]
        mutant = _pm(P[[k]], problem.xl, problem.xu, rng.uniform(5, 30), False, rng)[0]
        Xp[k] = mutant if rng.random(1)[0] <= 0.9 else P[k]  # pymoo's PM(prob=0.9)
        self.S, self.V_next = S, Vp
        return Xp

    def _move(self, X: np.ndarray, P: np.ndarray, S: np.ndarray,
              V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """pymoo's ``pso_equation``: new positions and velocities (at most ``V_max``)."""
        r1, r2 = self.random_state.random(X.shape), self.random_state.random(X.shape)
        V = np.clip(self.w * V + self.c1 * r1 * (P - X) + self.c2 * r2 * (S - X),
                    -self.V_max, self.V_max)
        return X + V, V

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        better = _improved(self.P, self.F, self.CV, X, F, CV)
        self.P[better], self.F[better], self.CV[better] = X[better], F[better], CV[better]
        self.X, self.V = X, self.V_next
        if self.adaptive:
            self._adapt()

    def _adapt(self) -> None:
        """pymoo's fuzzy rules: the swarm's spread around the social best picks a strategy."""
        span = self.problem.xu - self.problem.xl
        spread = _norm_distances(self.P, self.P, span).sum(axis=1) / (len(self.P) - 1)
        g = _norm_distances(self.S, self.P, span).mean()
        f = (g - spread.min()) / (spread.max() - spread.min() + 1e-32)
        strategy = int(np.argmax([S1_exploration(f), S2_exploitation(f), S3_convergence(f),
                                  S4_jumping_out(f)])) + 1
        delta = 0.05 + (self.random_state.random() * 0.05)
        c1, c2 = self.c1, self.c2
        if strategy == 1:
            c1, c2 = c1 + delta, c2 - delta
        elif strategy == 2:
            c1, c2 = c1 + 0.5 * delta, c2 - 0.5 * delta
        elif strategy == 3:
            c1, c2 = c1 + 0.5 * delta, c2 + 0.5 * delta
        else:
            c1, c2 = c1 - delta, c2 + delta
        c1, c2 = max(1.5, min(2.5, c1)), max(1.5, min(2.5, c2))
        if c1 + c2 > 4.0:
            c1 = 4.0 * (c1 / (c1 + c2))
            c2 = 4.0 * (c2 / (c1 + c2))  # with the new c1, as pymoo does
        self.c1, self.c2, self.w = c1, c2, 1 / (1 + 1.5 * np.exp(-2.6 * f))


class FrontCallback(Callback):
    """After each generation, hand NSGA-II's feasible front to the recorder; keep its points."""

    def __init__(self, recorder: Recorder) -> None:
        super().__init__()
        self.recorder = recorder
        self.X = np.zeros((0, 0))

    def notify(self, algorithm: ArrayNSGA2 | ArrayNSGA3) -> None:
        self.X, F = algorithm.front()
        self.recorder.front(F)


def run_pymoo(problem: Problem, preset: SolverPreset, seed: int, algorithm: Algorithm) -> Result:
    """Run a pymoo ``algorithm`` on ``problem`` within ``preset.budget`` evaluations.

    One objective: the result is the best feasible point evaluated (else the
    least infeasible one), with a KKT certificate. Several (NSGA-II): the
    feasible front of the final population is the result's Pareto set (NSGA-II, NSGA-III).
    """
    recorder = Recorder(problem)
    front = FrontCallback(recorder) if problem.n_obj > 1 else None
    minimize(PymooProblem(problem, recorder), algorithm, BudgetTermination(preset.budget, recorder),
             seed=int(seed), verbose=False, copy_algorithm=False, copy_termination=False,
             **({"callback": front} if front else {}))
    status = "feasible" if recorder.feasible else "infeasible"
    message = f"{algorithm.n_gen - 1} generations"
    if front is not None:
        X = front.X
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
          kind="population", options={"pop_size": _pop(50), **_VARIATION})
def ga(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """Genetic algorithm: tournament selection, SBX, polynomial mutation, no duplicates."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed, ArrayGA(o["pop_size"], **_variation(o)))


@register("pymoo.de", "pymoo differential evolution", kind="population",
          options={"pop_size": _pop(40, minimum=4),
                   "variant": Option("DE/rand/1/bin", "DE/<base>/<differences>/<crossover>",
                                     choices=DE_VARIANTS),
                   "CR": Option(0.9, "crossover rate", minimum=0.0, maximum=1.0),
                   "F": Option(0.8, "differential weight", minimum=0.0, maximum=2.0)})
def de(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """Differential evolution (Storn & Price) with pymoo's variants."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed, ArrayDE(**o))


@register("pymoo.pso", "pymoo particle swarm optimisation", kind="population",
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
    return run_pymoo(problem, preset, seed, ArrayPSO(**o))


@register("pymoo.nsga2", "pymoo NSGA-II (non-dominated sorting, crowding distance)",
          kind="population", multi_objective=True, options={"pop_size": _pop(100), **_VARIATION})
def nsga2(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """NSGA-II for two or more objectives; one objective works too (a plain GA)."""
    o = resolve_options(preset)
    return run_pymoo(problem, preset, seed, ArrayNSGA2(o["pop_size"], **_variation(o)))


def _several_objectives(problem: Problem, options: dict[str, Any]) -> None:
    """Refuse a problem of one objective before a study runs (:func:`reference_directions` says why)."""
    reference_directions(options["pop_size"], problem.n_obj)


@register("pymoo.nsga3", "pymoo NSGA-III (non-dominated sorting, niching on Das–Dennis reference "
          "directions)", kind="population", multi_objective=True, precheck=_several_objectives,
          options={"pop_size": _pop(100, minimum=3), **_VARIATION,
                   "crossover_prob": Option(1.0, "probability that a mating pair is recombined (SBX)",
                                            minimum=0.0, maximum=1.0),
                   "crossover_eta": Option(30.0, "SBX distribution index: larger keeps children near "
                                                 "parents", minimum=1.0)})
def nsga3(problem: Problem, preset: SolverPreset, seed: int) -> Result:
    """NSGA-III for two or more objectives: reference directions from ``pop_size`` and the objectives."""
    o = resolve_options(preset)
    ref_dirs = reference_directions(o["pop_size"], problem.n_obj)
    return run_pymoo(problem, preset, seed, ArrayNSGA3(o["pop_size"], ref_dirs, **_variation(o)))
